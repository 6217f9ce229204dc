# A sweep on a running Ray cluster (hydra-ray-launcher: pip install hydra-ray-launcher; start
# the cluster first: `ray start --head` on one node, `ray start --address=<head>:6379` on others).
#   phalanx train -m hydra/launcher=ray_cluster threads=8 algo=mapf_dqn,centralized,maddpg seed=0,1,2
# Each sweep job is one Ray task with the resources below; every node needs phalanx installed and
# hydra.sweep.dir on a shared filesystem. `hydra/launcher=ray` is the plugin's own preset (a
# local Ray instance). Fields: https://hydra.cc/docs/plugins/ray_launcher/
defaults:
  - ray

ray:
  init:
    address: auto      # or "ray://<head>:10001" for Ray Client
  remote:
    num_cpus: 8        # pass threads=<same number> so torch uses them
    num_gpus: 1
