# @package _global_
# Chapter 3 settings: joint ("tensorized") CNN per team, Adam lr 0.00025, gamma 0.99, target
# every 10,000 steps, minibatches of 250, epsilon piecewise 1 -> 0.01 over the first 1,000
# episodes (figure 3.4).
algo:
  mode: joint
  trunk: cnn
  lr: 0.00025
  gamma: 0.99
  target_update_interval: 10000
  learning_starts: 10000
  buffer:
    kind: uniform
    capacity: 1000000
    batch_size: 250
  exploration:
    kind: piecewise
    anneal_frames: 1000000
    values: [1.0, 0.5, 0.2, 0.05, 0.01]
