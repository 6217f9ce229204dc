# @package _global_
# The main job's learner settings (quick_mapf_dqn: 32 steps of 32 transitions per agent and
# iteration, lr 1e-4, averaged target every 500 steps) with a larger memory, and the main job's
# exploring walk when nothing is in view (experiment_env_algo/quick_formation_dqn.yaml).
defaults:
  - quick_mapf_dqn
  - _self_
algo:
  buffer:
    capacity: 500000
  exploration:
    empty_view: explore
