# @package _global_
# The main job's learner settings (quick_mapf_dqn: 32 steps of 32 transitions per agent and
# iteration, lr 1e-3, averaged target every 200 steps) with a larger memory.
defaults:
  - quick_mapf_dqn
  - _self_
algo:
  buffer:
    capacity: 500000
