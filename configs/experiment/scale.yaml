# @package _global_
# The thesis's scale on a CPU, no hand-written help (assist=none): MAPF-DQN trained on random
# patterns through a curriculum of grids, one agent per landmark, 40x40 (80 agents), then
# 80x80 (200), then 150x150 (532, the landmark count of the thesis's X); evaluated on the
# 150x150 X. 93 minutes end to end on one core of a 2-core CPU beside other jobs (40x40: 40
# min, 80x80: 28, 150x150: 25), under 6 GB in the 150x150 phase (2M-transition memory
# included); one seed covered 0.54 of the 150x150 X (results/scale).
#   phalanx train experiment=scale
#   phalanx evaluate <run> env.shape=x env.n_landmarks=null episodes=2 tag=x150
defaults:
  - override /env: formation
  - override /algo: mapf_dqn

preset: scale
assist: none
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
# the networks are built for the first phase's 80 agents; agent i of a larger team acts with
# network i mod 80 (algo.extra_agents) and every network trains on the one central memory.
# Updates per batch keep the quick preset's replay ratio (1.28 agent transitions drawn per
# agent transition collected: 32 per network and update).
env_schedule:
  - from_frames: 200000
    env: {height: 80, width: 80, n_landmarks: 200, max_steps: 250}
    updates_per_batch: 100
  - from_frames: 300000
    env: {height: 150, width: 150, n_landmarks: 532, max_steps: 500}
    updates_per_batch: 532
collector:
  num_envs: 4
  frames_per_batch: null
train:
  total_frames: 340000
  checkpoint_every: 10
eval:
  every: 0
  episodes: 2
  final_episodes: 2
  num_envs: 2
  env:
    shape: x
    n_landmarks: null
sections:
  # MADDPG's first phase at the DQN family's optimizer steps per batch (the phases above set
  # every learner's), its exploration over the first half as theirs
  - when: {family: maddpg}
    values:
      algo:
        updates_per_batch: 24
        exploration:
          anneal_frames: ${frac:${train.total_frames},0.5}
  - when: {family: dqn}
    values:
      algo:
        lr: 0.0001
        gamma: 0.9
        learning_starts: 2000
        updates_per_batch: 24
        target_update_interval: 500
        buffer:
          capacity: 2000000
          batch_size: 32
          beta_frames: ${train.total_frames}
        exploration:
          anneal_frames: ${frac:${train.total_frames},0.5}
