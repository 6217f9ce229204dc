# @package _global_
# Thesis chapter 5 (figures 5.4-5.10), for a GPU: MAPF-DQN on a 150x150 grid with a new random
# pattern of 700 landmarks at every episode (one agent per landmark), 10,000 episodes.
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
  frames_per_batch: null
train:
  total_frames: 5000000
  checkpoint_every: 5
eval:
  every: 20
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
