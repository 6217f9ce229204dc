# @package _global_
# Chapter 4 settings: Adam lr 0.00025, gamma 0.99, target every 10,000 steps, minibatches of
# 256, proportional prioritized replay, epsilon piecewise 1 -> 0.01 (figure 3.4) over the first
# 2,000 of 5,000 episodes.
algo:
  mode: joint
  trunk: cnn
  lr: 0.00025
  gamma: 0.99
  target_update_interval: 10000
  learning_starts: 10000
  buffer:
    kind: prioritized
    capacity: 1000000
    batch_size: 256
    beta_frames: ${train.total_frames}
  exploration:
    kind: piecewise
    anneal_frames: 2000000
    values: [1.0, 0.5, 0.2, 0.05, 0.01]
