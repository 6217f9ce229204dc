# @package _global_
defaults:
  - thesis_ch3_dqn
  - _self_
