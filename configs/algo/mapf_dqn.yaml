# MAPF-DQN (ch. 5): per-agent nets, central prioritized memory, averaged target (eq. 5.1), double target (eq. 5.2); ch. 5 hyper-parameters.
defaults:
  - mapf_dqn_config
  - _self_

mode: per_agent
trunk: mlp
hidden_sizes: [256, 256]
channels: [32, 32]
double_dqn: true
dueling: false
recurrent: false
sequence_length: 0
burn_in: 0
lr: 0.0001
gamma: 0.9
n_step: 1
target_update_interval: 10000
updates_per_batch: 1
learning_starts: 1000
max_grad_norm: 10.0
buffer:
  kind: prioritized
  capacity: 1000000
  batch_size: 128
  alpha: 0.6
  beta: 0.4
  beta_frames: 1000000
  eps: 1.0e-6
  storage: auto
exploration:
  kind: linear
  anneal_frames: 1000000
  fractions: [0.0, 0.1, 0.3, 0.6, 1.0]
  values: [0.5, 0.01]
  eval_epsilon: 0.0
identical_init: true
extra_agents: modulo
test_network: own
consensus: 0.0
