# @package _global_
# About 2 hours of one CPU core: the main job's learner on random patterns of 80 landmarks at
# 40x40, evaluated zero-shot on the thesis's large case, a 150x150 X with one agent per
# landmark (532 agents; figure 5.9: 510-550).
defaults:
  - override /env: formation
  - override /algo: mapf_dqn

preset: long
env:
  height: 40
  width: 40
  shape: random
  n_agents: null
  n_landmarks: 80
  view_radius: 3
  max_steps: 150
  history: true
  team_reward: 10.0
  approach_reward: 2.0
collector:
  num_envs: 8
  frames_per_batch: null
train:
  total_frames: 480000
  checkpoint_every: 10
eval:
  every: 100
  episodes: 2
  final_episodes: 4
  num_envs: 2
  env:
    height: 150
    width: 150
    shape: x
    n_agents: null
    n_landmarks: null
    max_steps: 300
sections:
  # Every learner: the main job's optimizer steps per batch, exploration over the first half
  # and the DQN family its target pace (a MAPF-DQN preset: the other learners train, but not at
  # the comparison's equal replay ratio; compare methods with the quick preset).
  - when: {family: [dqn, maddpg]}
    values:
      algo:
        updates_per_batch: 32
        buffer:
          beta_frames: ${train.total_frames}
        exploration:
          anneal_frames: ${frac:${train.total_frames},0.5}
  - when: {family: dqn}
    values:
      algo:
        target_update_interval: 200
  # The quick preset's MAPF-DQN settings with a larger memory (no assist unless asked, as
  # every preset: e.g. `phalanx train experiment=long assist=search`).
  - when: {algo: mapf_dqn}
    values:
      algo:
        lr: 0.0001
        learning_starts: 2000
        updates_per_batch: 32
        target_update_interval: 200
        buffer:
          capacity: 500000
          batch_size: 32
          beta_frames: ${train.total_frames}
        exploration:
          anneal_frames: ${frac:${train.total_frames},0.5}
