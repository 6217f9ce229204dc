# A sweep as a Slurm job array (hydra-submitit-launcher: pip install hydra-submitit-launcher).
#   phalanx train -m hydra/launcher=slurm hydra.launcher.partition=gpu threads=8 \
#       experiment=thesis_ch5 algo=mapf_dqn,centralized,maddpg seed=0,1,2
# Each sweep job is one Slurm task; outputs go to hydra.sweep.dir (it must be on a filesystem
# the nodes share), Slurm logs to <sweep dir>/.submitit/<job id>/. Edit the values below (or
# override them as hydra.launcher.<key>=...) for your cluster; every field of the plugin's
# `submitit_slurm` is accepted: https://hydra.cc/docs/plugins/submitit_launcher/
defaults:
  - submitit_slurm

partition: null        # your GPU partition, e.g. gpu
account: null          # your Slurm account, if the cluster charges one
qos: null
timeout_min: 720       # wall-clock limit of each job (a resumable run: train.stop_after_iterations)
nodes: 1
tasks_per_node: 1
cpus_per_task: 8       # pass threads=<same number> so torch uses them (a multirun defaults to 1)
gpus_per_node: 1
mem_gb: 64
array_parallelism: 32  # at most this many sweep jobs run at once
setup: []              # shell lines run before each job, e.g. ["source ~/phalanx/.venv/bin/activate"]
