env_name: battle
algo_name: dqn
env:
  height: 24
  width: 24
  n_per_team: 12
  view_radius: 3
  max_steps: 200
  hp: 3
  obstacle_density: 0.0
  layout: null
  rewards:
    step: -0.01
    attack_miss: -0.01
    attack_hit: 1.0
    attacked: -1.0
    death: -5.0
    kill: 5.0
algo:
  mode: shared
  trunk: mlp
  hidden_sizes:
  - 256
  - 256
  channels:
  - 32
  - 32
  double_dqn: false
  dueling: false
  recurrent: false
  lr: 0.0005
  gamma: 0.99
  target_update_interval: 500
  updates_per_batch: 100
  learning_starts: 2000
  max_grad_norm: 10.0
  buffer:
    kind: uniform
    capacity: 200000
    batch_size: 128
    alpha: 0.6
    beta: 0.4
    beta_frames: 160000
    eps: 1.0e-06
    storage: auto
  exploration:
    kind: piecewise
    anneal_frames: 160000
    fractions:
    - 0.0
    - 0.1
    - 0.3
    - 0.6
    - 1.0
    values:
    - 1.0
    - 0.5
    - 0.2
    - 0.05
    - 0.01
    eval_epsilon: 0.0
    empty_view: policy
collector:
  num_envs: 8
  frames_per_batch: null
train:
  total_frames: 160000
  checkpoint_every: 10
  stop_after_iterations: null
  clear_memory_each_episode: false
  final_replay: false
  progress: true
eval:
  every: 10
  episodes: 8
  final_episodes: 32
  num_envs: null
  gif: true
  gif_fps: 8
  seed_offset: 10000
  opponent: scripted
  env: {}
  zero_shot: []
  zero_shot_env: {}
  zero_shot_episodes: 4
logger:
  backend: csv
  project: phalanx
seed: 4
device: auto
resume: null
opponent: self
opponent_mix: 0.5
opponent_schedule:
- from_frames: 80000
  opponent: self+scripted
  opponent_mix: 0.5
- from_frames: 140000
  opponent: self+scripted+random
  opponent_mix: 0.75
threads: 1
