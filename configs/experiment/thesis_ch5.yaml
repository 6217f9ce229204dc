# @package _global_
# Thesis chapter 5 (figures 5.4-5.10), for a GPU: MAPF-DQN on a 150x150 grid with a new random
# pattern of 700 landmarks at every episode (one agent per landmark), 10,000 episodes, one
# optimizer step per timestep (docs/experiments.md: the arithmetic that takes).
# Figure 5.4 (view radius):  phalanx train -m experiment=thesis_ch5 env.view_radius=1,2,3,4,5 seed=0,1,2
# Figures 5.5-5.8 (teams):   phalanx train -m experiment=thesis_ch5 env.n_teams=1,2,3,4,5
# Figure 5.9 (zero-shot X):  phalanx evaluate <run> env.shape=x env.n_agents=null episodes=10
defaults:
  - override /env: formation
  - override /algo: mapf_dqn

preset: thesis_ch5
env:
  height: 150
  width: 150
  shape: random
  n_agents: null
  n_landmarks: 700
  view_radius: 3
  # the thesis does not give the episode length
  max_steps: 500
  history: true
collector:
  num_envs: 8
  # 100 steps of each sub-env per batch, then as many optimizer steps (sections below)
  frames_per_batch: 800
train:
  total_frames: 5000000
  checkpoint_every: 25
eval:
  every: 100
  episodes: 8
  final_episodes: 10
sections:
  # Chapter 5: lr 0.0001, gamma 0.9, minibatches of 128, epsilon linear 0.5 -> 0.01 over half.
  - when: {algo: [mapf_dqn, dqn, ddqn, dueling_dqn, dueling_ddqn]}
    values:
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
  # One optimizer step per env step of every learner (the thesis updates the online network
  # after every timestep, its target every 10,000 of them): the memory is replayed at the
  # thesis's rate, and the target interval counts the thesis's timesteps.
  - when: {family: [dqn, maddpg]}
    values:
      algo:
        updates_per_batch: ${collector.frames_per_batch}
