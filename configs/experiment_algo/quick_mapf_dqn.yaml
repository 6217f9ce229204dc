# @package _global_
# MAPF-DQN at CPU scale: many cheap optimizer steps. 30 per-agent nets cost 30x a shared one
# per step, so each agent trains on 32 transitions (not 128) and the team takes 32 steps per
# iteration, at lr 1e-4 with the target (the agents' mean) every 500 steps.
# Measured on the main job (zero-shot 40x40, 200 steps, 8 episodes, seeds 0-2, spiral /
# spiral2 / letter_f / letter_e; RESULTS.md), all with the exploring walk of
# experiment_env_algo/quick_formation_dqn.yaml:
#   lr 1e-3, target every 200 steps (until 2026-12-15): 0.81 / 0.61 / 0.56 / 0.55
#   lr 3e-4, target every 500 steps:                      0.83 / 0.68 / 0.65 / 0.62
#   lr 1e-4, target every 500 steps (these settings):     0.83 / 0.77 / 0.79 / 0.77
# (greedy bot 0.83 / 0.66 / 0.63 / 0.63). The higher rates learn the commit-on-arrival reply
# faster, which seals the interiors of thick shapes. Earlier, quick_dqn's 8 steps x 128 at lr
# 1e-4 ... 1e-3 (no approach term) froze by step 25 (spiral / letter_f 0.37 / 0.20 at 40k frames).
defaults:
  - quick_dqn
  - _self_
algo:
  lr: 0.0001
  updates_per_batch: 32
  target_update_interval: 500
  buffer:
    batch_size: 32
