# @package _global_
# Discrete MADDPG at CPU scale: as many optimizer steps per batch as the DQN family, a team memory
# of 20,000 team transitions; soft target updates every step (quick_dqn's target_update_interval
# would be wrong here: it is the soft-update interval).
algo:
  learning_starts: 2000
  updates_per_batch: 20
  buffer:
    capacity: 20000
  exploration:
    anneal_frames: ${frac:${train.total_frames},0.5}
