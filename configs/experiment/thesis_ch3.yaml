# @package _global_
# Thesis chapter 3 (table 3.1, figures 3.5-3.6), for a GPU: two teams of 100 agents (the table
# sweeps 100..400) with view radius k = 3 (3..6), each team one "tensorized" joint network
# (Double DQN), both learning (self-play), episodes of at most 1,000 steps, 2,000 episodes.
# Table 3.1:
#   phalanx train -m experiment=thesis_ch3 env.n_per_team=100,200,300,400 env.view_radius=3,4,5,6
# The thesis gives no map size: 64x64 leaves room for two spawn squares of 400.
# Learner values: experiment_algo/thesis_ch3_<algo>.yaml.
defaults:
  - override /env: battle
  - override /algo: ddqn

env:
  height: 64
  width: 64
  n_per_team: 100
  view_radius: 3
  max_steps: 1000
  hp: 3
opponent: self
collector:
  num_envs: 16
  frames_per_batch: null
train:
  total_frames: 2000000
  checkpoint_every: 5
eval:
  every: 10
  episodes: 10
  final_episodes: 50
