# @package _global_
# At most about 2 hours on a 2-core CPU: MAPF-DQN on random patterns of a 40x40 grid, evaluated
# zero-shot on the thesis's large case, a 150x150 X with 510 agents (figure 5.9: 94 %).
# Measured with one thread on a busy 2-core machine: ~18 s per iteration of 1,200 frames
# (learner 70 %), ~65 s per evaluation episode on the X; 400 iterations + 4 evaluations.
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
