# Uniform random actions (trains nothing).
defaults:
  - random_config
  - _self_
