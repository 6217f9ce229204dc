defaults:
  - pettingzoo_config
  - _self_

env_path: "phalanx.envs.pettingzoo_api:battle_parallel_env"
max_steps: 100
channels_first: false
parallel: false
extra: {}
