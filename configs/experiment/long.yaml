# @package _global_
# At most about 2 hours of one CPU core: the main job's policy (MAPF-DQN with the quick learner
# settings of experiment_algo/long_mapf_dqn.yaml, two-frame views, the team term) trained on
# random patterns of 80 landmarks on a 40x40 grid, evaluated zero-shot on the thesis's large
# case, a 150x150 X with 510 agents (figure 5.9: 94 %).
# Measured with one thread on a busy 2-core machine, with quick_dqn's learner steps (20 x 128
# per agent): ~18 s per iteration of 1,200 frames (learner 70 %), ~65 s per evaluation episode
# on the X; 400 iterations + 4 evaluations. quick_mapf_dqn's steps train on 1,024 transitions
# per agent and iteration (32 x 32) instead of 2,560, so this stays under 2 hours (not run
# in full yet).
defaults:
  - override /env: formation
  - override /algo: mapf_dqn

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
    n_agents: 510
    n_landmarks: null
    max_steps: 300
