# DQN (thesis ch. 2-3): one network per team, shared (parameter sharing) or joint mode.
defaults:
  - dqn_config
  - _self_

mode: shared
trunk: mlp
hidden_sizes: [256, 256]
channels: [32, 32]
double_dqn: false
dueling: false
recurrent: false
sequence_length: 0
burn_in: 0
lr: 0.0001
gamma: 0.99
n_step: 1
target_update_interval: 10000
updates_per_batch: 1
learning_starts: 1000
max_grad_norm: 10.0
buffer:
  kind: uniform
  capacity: 1000000
  batch_size: 128
  alpha: 0.6
  beta: 0.4
  beta_frames: 1000000
  eps: 1.0e-6
  storage: auto
exploration:
  kind: piecewise
  anneal_frames: 1000000
  fractions: [0.0, 0.1, 0.3, 0.6, 1.0]
  values: [1.0, 0.5, 0.2, 0.05, 0.01]
  eval_epsilon: 0.0
