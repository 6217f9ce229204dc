# @package _global_
defaults:
  - thesis_ch5_mapf_dqn
  - _self_
