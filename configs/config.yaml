# Root config of `phalanx train`: the schema `phalanx_config` (phalanx/config.py), the env and
# the algorithm, then one experiment preset (its `sections` hold its env- and algorithm-specific
# values). `phalanx train --cfg job` shows where every value comes from.
defaults:
  - phalanx_config
  - env: formation
  - algo: mapf_dqn
  - experiment: quick
  - _self_

hydra:
  run:
    dir: runs/${hydra:runtime.choices.env}-${hydra:runtime.choices.algo}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
