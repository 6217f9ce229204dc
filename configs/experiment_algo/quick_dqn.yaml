# @package _global_
# DQN family at CPU scale: small memory, frequent targets, epsilon annealed over half the budget.
algo:
  learning_starts: 2000
  updates_per_batch: 20
  target_update_interval: 500
  buffer:
    capacity: 200000
    beta_frames: ${train.total_frames}
  exploration:
    anneal_frames: ${frac:${train.total_frames},0.5}
