# CTDT (ch. 4): joint CNN per team, prioritized replay (alpha = lambda, eps = mu), test phase by decentralize().
defaults:
  - ctdt_config
  - _self_

mode: joint
trunk: cnn
hidden_sizes: [256, 256]
channels: [32, 32]
double_dqn: true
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
  kind: prioritized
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
# the decentralized head: the exact least-squares fit over 32 minibatches of the memory
# (adam: one step at finetune_lr per minibatch)
finetune: lstsq
finetune_lr: 0.001
finetune_steps: 32
# what evaluations play: each agent's fine-tuned copy (the test phase) or, as a diagnostic, the
# joint network itself
evaluate_with: decentralized
