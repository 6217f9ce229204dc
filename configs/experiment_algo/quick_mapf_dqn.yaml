# @package _global_
defaults:
  - quick_dqn
  - _self_
