# @package _global_
# Thesis chapter 3 (table 3.1, figures 3.5-3.6), for a GPU: two teams of 100 agents (the table
# sweeps 100..400) with view radius k = 3 (3..6), each team one "tensorized" joint network
# (Double DQN), both learning (self-play), episodes of at most 1,000 steps, 2,000 episodes.
# Table 3.1:
#   phalanx train -m experiment=thesis_ch3 env.n_per_team=100,200,300,400 env.view_radius=3,4,5,6
defaults:
  - override /env: battle
  - override /algo: ddqn

preset: thesis_ch3
env:
  # the thesis gives no map size: 64x64 leaves room for two spawn squares of 400
  height: 64
  width: 64
  n_per_team: 100
  view_radius: 3
  max_steps: 1000
  hp: 3
opponent: self
collector:
  num_envs: 16
  # 100 steps of each sub-env per batch, then as many optimizer steps (sections below)
  frames_per_batch: 1600
train:
  total_frames: 2000000
  checkpoint_every: 50
eval:
  every: 100
  episodes: 10
  final_episodes: 50
sections:
  # Chapter 3: joint CNN, Adam lr 0.00025, minibatches of 250, epsilon of figure 3.4.
  - when: {algo: [dqn, ddqn, dueling_dqn, dueling_ddqn]}
    values:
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
  # One optimizer step per env step of every learner (the thesis updates the online network
  # after every timestep, its target every 10,000 of them): the memory is replayed at the
  # thesis's rate, and the target interval counts the thesis's timesteps.
  - when: {family: [dqn, maddpg]}
    values:
      algo:
        updates_per_batch: ${collector.frames_per_batch}
