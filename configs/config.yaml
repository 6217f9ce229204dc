# Root config of `phalanx train`: schema `phalanx_config` (phalanx/config.py), then the groups.
# `experiment_env/<experiment>_<env>.yaml` (optional) specializes a preset for one env.
defaults:
  - phalanx_config
  - env: formation
  - algo: mapf_dqn
  - experiment: quick
  - optional experiment_env: ${experiment}_${env}
  - _self_

hydra:
  run:
    dir: runs/${hydra:runtime.choices.env}-${hydra:runtime.choices.algo}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
