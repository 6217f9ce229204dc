# @package _global_
# Chapter 5 settings: lr 0.0001, gamma 0.9, minibatches of 128, target (the agents' mean) every
# 10,000 steps, shared memory of 1,000,000, epsilon linear 0.5 -> 0.01 over the first half.
algo:
  lr: 0.0001
  gamma: 0.9
  target_update_interval: 10000
  learning_starts: 10000
  buffer:
    kind: prioritized
    capacity: 1000000
    batch_size: 128
    beta_frames: ${train.total_frames}
  exploration:
    kind: linear
    anneal_frames: ${frac:${train.total_frames},0.5}
    values: [0.5, 0.01]
