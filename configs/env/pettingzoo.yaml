defaults:
  - pettingzoo_config
  - _self_

env_path: "pettingzoo.mpe:simple_spread_v3"
max_steps: 100
extra: {}
