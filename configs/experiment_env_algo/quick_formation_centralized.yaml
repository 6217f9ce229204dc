# @package _global_
# The exploring walk of quick_formation_dqn.yaml.
defaults:
  - quick_formation_dqn
  - _self_
