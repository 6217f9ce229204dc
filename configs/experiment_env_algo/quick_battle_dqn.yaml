# @package _global_
# Quick battle, DQN family (shared net): 100 optimizer steps per team and iteration (a replay
# ratio of ~0.7 instead of quick_dqn's ~0.13), lr 5e-4, target every 500 steps, epsilon
# annealed over 160k frames whatever the budget (the measured curriculum switches to the
# scripted bot at 80k frames, epsilon 0.1 there). Measured in issue 3 (seed 0, self-play):
# quick_dqn's 20 steps at lr 1e-4 won 16% against random and 0% against scripted after 300k
# frames; these settings wipe the random team after 80k frames.
algo:
  updates_per_batch: 100
  lr: 0.0005
  target_update_interval: 500
  exploration:
    anneal_frames: 160000
