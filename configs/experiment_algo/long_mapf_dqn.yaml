# @package _global_
defaults:
  - quick_mapf_dqn
  - _self_
algo:
  buffer:
    capacity: 500000
