env_name: formation
algo_name: maddpg
env:
  height: 6  # experiment/sanity.yaml
  width: 6  # experiment/sanity.yaml
  n_agents: null
  n_landmarks: 2  # experiment/sanity.yaml
  shape: random
  n_teams: 1
  view_radius: 2  # experiment/sanity.yaml
  max_steps: 20  # experiment/sanity.yaml
  obstacle_density: 0.0
  layout: null
  team_reward: 10.0  # experiment/sanity.yaml
  approach_reward: 2.0  # experiment/sanity.yaml
  idle_reward: 0.0
  success_threshold: 0.85
  history: false
  history_frames: 2
  memory: false
algo:
  share_actor_params: true  # experiment/sanity.yaml [algo=maddpg]
  extra_agents: modulo
  trunk: mlp
  recurrent: false
  sequence_length: 0
  burn_in: 0
  critic: pooled_heads  # command line
  critic_trunk: mlp  # experiment/sanity.yaml [algo=maddpg]
  hidden_sizes:
  - 256
  - 256
  channels:
  - 32
  - 32
  temperature: 1.0
  actor_lr: 0.001  # experiment/sanity.yaml [algo=maddpg]
  critic_lr: 0.0003  # experiment/sanity.yaml [algo=maddpg]
  gamma: 0.9
  n_step: 1
  tau: 0.01
  logit_penalty: 0.001
  actor_objective: own
  critic_warmup: 0
  actor_update_interval: 1
  target_update_interval: 1
  updates_per_batch: 8  # experiment/sanity.yaml [algo=maddpg]
  learning_starts: 500  # experiment/sanity.yaml [algo=maddpg]
  max_grad_norm: 10.0
  buffer:
    kind: uniform
    capacity: 20000  # experiment/sanity.yaml [algo=maddpg]
    batch_size: 64  # experiment/sanity.yaml [algo=maddpg]
    alpha: 0.6
    beta: 0.4
    beta_frames: 1000000
    eps: 1.0e-06
    storage: auto
  exploration:
    kind: linear
    anneal_frames: 24000  # experiment/sanity.yaml [algo=maddpg]
    fractions:
    - 0.0
    - 0.1
    - 0.3
    - 0.6
    - 1.0
    values:  # experiment/sanity.yaml [algo=maddpg]
    - 1.0
    - 0.05
    eval_epsilon: 0.0
collector:
  num_envs: 8
  frames_per_batch: null
  num_workers: 1
  backend: local
  ray_address: null
train:
  total_frames: 48000  # experiment/sanity.yaml
  checkpoint_every: 50  # experiment/sanity.yaml
  stop_after_iterations: null
  clear_memory_each_episode: false
  final_replay: true
  progress: false  # command line
  overwrite: false
eval:
  every: 25  # experiment/sanity.yaml
  episodes: 32  # experiment/sanity.yaml
  final_episodes: 64  # experiment/sanity.yaml
  num_envs: null
  gif: false  # experiment/sanity.yaml
  gif_fps: 8
  seed_offset: 10000
  opponent: null
  env: {}
  zero_shot: []
  zero_shot_env: {}
  zero_shot_episodes: 4
  select: best  # experiment/sanity.yaml
  validation_seed_offset: 20000
logger:
  backend: csv
  project: phalanx
  run_name: null
  group: null
  uri: null
seed: 2  # command line
device: auto
resume: null
opponent: self
opponent_mix: 0.5
opponent_schedule: []
env_schedule: []
threads: 1  # command line
assist: none
preset: sanity  # experiment/sanity.yaml
sections: []
