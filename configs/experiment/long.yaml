# @package _global_
# At most about 2 hours of one CPU core: the main job's policy (MAPF-DQN with the quick learner
# settings of experiment_algo/long_mapf_dqn.yaml, two-frame views, the team and approach terms)
# trained on random patterns of 80 landmarks on a 40x40 grid, evaluated zero-shot on the
# thesis's large case, a 150x150 X with 510 agents (figure 5.9: 94 %).
# Measured 2026-12-15 (later session), seed 0, one thread beside one other run: 56 min of
# training (per iteration: learner 5.2 s, env 2.1 s, buffer 0.1 s), about 60 min in all;
# coverage of the X 0.53 at 120k frames, 0.56 at the end (greedy 0.56, random 0.16; the
# previous learner, lr 1e-3 without the exploring walk, 0.36). The X has 756 landmarks, so 510
# agents cover at most 0.67 of it (RESULTS.md). Seed 1: 0.56 too (3,256 s of training); with
# one agent per landmark (eval env.n_agents=null, 756 agents) both cover 0.65 (greedy 0.65).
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
