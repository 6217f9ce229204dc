defaults:
  - battle_config
  - _self_

height: 24
width: 24
n_per_team: 12
view_radius: 3
max_steps: 200
hp: 3
obstacle_density: 0.0
layout: null
rewards:
  step: -0.01
  attack_miss: -0.01
  attack_hit: 1.0
  attacked: -1.0
  death: -5.0
  kill: 5.0
