# Root config of `phalanx train`: schema `phalanx_config` (phalanx/config.py), then the groups.
# `experiment_env/<experiment>_<env>.yaml` and `experiment_algo/<experiment>_<algo>.yaml`
# (both optional) specialize a preset for one env and one algorithm;
# `experiment_env_algo/<experiment>_<env>_<algo>.yaml` (optional, last) for one pair.
defaults:
  - phalanx_config
  - env: formation
  - algo: mapf_dqn
  - experiment: quick
  - optional experiment_env: ${experiment}_${env}
  - optional experiment_algo: ${experiment}_${algo}
  - optional experiment_env_algo: ${experiment}_${env}_${algo}
  - _self_

hydra:
  run:
    dir: runs/${hydra:runtime.choices.env}-${hydra:runtime.choices.algo}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
