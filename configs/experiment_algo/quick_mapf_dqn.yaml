# @package _global_
# MAPF-DQN at CPU scale: many cheap optimizer steps. 30 per-agent nets cost 30x a shared one
# per step, so each agent trains on 32 transitions (not 128) and the team takes 32 steps per
# iteration at lr 1e-3, target (the agents' mean) every 200 steps. Measured on the main job at
# 40k frames, seed 0 (zero-shot 40x40, 200 steps, spiral / letter_f coverage): quick_dqn's
# 8 steps x 128 at lr 1e-4 ... 1e-3 reached 0.37 / 0.20 (below random, 0.53 / 0.34): the
# greedy policy froze by step 25; these settings reached 0.62 / 0.38 at the same CPU time.
# The full main job (100k frames, ~6.8 min CPU), seeds 0-2: 0.62 +- 0.04 / 0.36 +- 0.03, short
# of the targets (greedy bot 0.83 / 0.63; shared ddqn at this budget 0.75 / 0.45).
defaults:
  - quick_dqn
  - _self_
algo:
  lr: 0.001
  updates_per_batch: 32
  target_update_interval: 200
  buffer:
    batch_size: 32
