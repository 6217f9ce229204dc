# Discrete MADDPG (ch. 5 baseline): Gumbel-softmax actors, one centralized critic per team, DDPGLoss with soft target updates.
defaults:
  - maddpg_config
  - _self_

share_actor_params: false
extra_agents: modulo
trunk: mlp
# actors with a GRU over the view history (env.history=true)
recurrent: false
critic: joint
critic_trunk: cnn
hidden_sizes: [256, 256]
channels: [32, 32]
temperature: 1.0
actor_lr: 0.0001
critic_lr: 0.001
gamma: 0.9
n_step: 1
tau: 0.01
logit_penalty: 0.001
actor_objective: own
critic_warmup: 0
actor_update_interval: 1
target_update_interval: 1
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
  kind: linear
  anneal_frames: 1000000
  fractions: [0.0, 0.1, 0.3, 0.6, 1.0]
  values: [0.5, 0.01]
  eval_epsilon: 0.0
