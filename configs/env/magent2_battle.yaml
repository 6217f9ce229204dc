defaults:
  - magent2_battle_config
  - _self_

map_size: 45
max_cycles: 300
minimap_mode: false
parallel: false
extra: {}
