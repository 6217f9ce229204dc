# @package _global_
# Thesis chapter 4 (tables 4.2-4.3, figures 4.5-4.8), for a GPU: CTDT, a centralized joint
# network per team over (o_t, o_{t-1}, a_{t-1}, ids) with proportional prioritized replay,
# trained by self-play for 5,000 episodes of at most 1,000 steps, teams of 100 (figures: 100..400).
# The four variants and the chapter-3 "POMDP" baseline:
#   phalanx train -m experiment=thesis_ch4 algo.double_dqn=false,true algo.dueling=false,true seed=0,1,2
#   phalanx train -m experiment=thesis_ch4 algo=dqn seed=0,1,2
# then the test phase against a DQN team (50 episodes, no exploration):
#   phalanx evaluate <ctdt_run> opponent=<dqn_run> episodes=50
defaults:
  - override /env: battle
  - override /algo: ctdt

preset: thesis_ch4
env:
  height: 64
  width: 64
  n_per_team: 100
  view_radius: 3
  max_steps: 1000
opponent: self
collector:
  num_envs: 16
  # 100 steps of each sub-env per batch, then as many optimizer steps (sections below)
  frames_per_batch: 1600
train:
  total_frames: 5000000
  checkpoint_every: 50
eval:
  every: 100
  episodes: 10
  final_episodes: 50
sections:
  # Chapter 4: Adam lr 0.00025, minibatches of 256, prioritized replay, epsilon over 2,000
  # episodes. The DQN variants run chapter 3's joint network (table 4.2's POMDP baseline).
  - when: {algo: [ctdt, dqn, ddqn, dueling_dqn, dueling_ddqn]}
    values:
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
  # One optimizer step per env step of every learner (the thesis updates the online network
  # after every timestep, its target every 10,000 of them): the memory is replayed at the
  # thesis's rate, and the target interval counts the thesis's timesteps.
  - when: {family: [dqn, maddpg]}
    values:
      algo:
        updates_per_batch: ${collector.frames_per_batch}
