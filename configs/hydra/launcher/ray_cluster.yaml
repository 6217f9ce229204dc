# A sweep on a running Ray cluster (hydra-ray-launcher: pip install -e ".[ray]"). Start the
# cluster first (docs/sweeps.md): `ray get-auth-token --generate` (Ray 2.61 authenticates by
# token; every node needs the same one), `ray start --head` on one node,
# `ray start --address=<head>:6379` on the others.
#   phalanx train -m hydra/launcher=ray_cluster algo=mapf_dqn,centralized,maddpg seed=0,1,2
# Each sweep job is one Ray task with the resources below (one CPU, as a multirun's one torch
# thread; for GPU jobs: hydra.launcher.ray.remote.num_gpus=1 threads=<num_cpus> device=cuda);
# every node needs phalanx installed and hydra.sweep.dir on a shared filesystem.
# `hydra/launcher=ray` is the plugin's own preset (a local Ray instance).
# Fields: https://hydra.cc/docs/plugins/ray_launcher/ ; tried end to end by bench/ray_sweep.py.
defaults:
  - ray

ray:
  init:
    address: auto      # or "ray://<head>:10001" for Ray Client
    # the plugin otherwise adds a 75 MB object store, which ray.init refuses when it connects
    # to a running cluster ("object_store_memory must not be provided")
    object_store_memory: null
  remote:
    num_cpus: 1
    num_gpus: 0
