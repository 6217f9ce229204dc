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
  sequence_length: 0
  burn_in: 0
  lr: 0.0005  # experiment/quick.yaml [env=battle, algo=dqn|ddqn|dueling_dqn|dueling_ddqn|ctdt]
  gamma: 0.99
  n_step: 1
  target_update_interval: 500  # experiment/quick.yaml [env=battle, algo=dqn|ddqn|dueling_dqn|dueling_ddqn|ctdt]
  updates_per_batch: 100  # experiment/quick.yaml [env=battle, algo=dqn|ddqn|dueling_dqn|dueling_ddqn|ctdt]
  learning_starts: 2000  # experiment/quick.yaml [family=dqn]
  max_grad_norm: 10.0
  buffer:
    kind: uniform
    capacity: 200000  # experiment/quick.yaml [family=dqn]
    batch_size: 128
    alpha: 0.6
    beta: 0.4
    beta_frames: 320000  # experiment/quick.yaml [family=dqn]
    eps: 1.0e-06
    storage: auto
  exploration:
    kind: piecewise
    anneal_frames: 160000  # experiment/quick.yaml [env=battle, algo=dqn|ddqn|dueling_dqn|dueling_ddqn|ctdt]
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
collector:
  num_envs: 8
  frames_per_batch: null
  num_workers: 1
  backend: local
  ray_address: null
train:
  total_frames: 320000  # experiment/quick.yaml [env=battle]
  checkpoint_every: 10
  stop_after_iterations: null
  clear_memory_each_episode: false
  final_replay: true
  progress: false  # command line
  overwrite: false
eval:
  every: 10  # experiment/quick.yaml
  episodes: 32  # experiment/quick.yaml [env=battle]
  final_episodes: 32  # experiment/quick.yaml
  num_envs: null
  gif: true
  gif_fps: 8
  seed_offset: 10000
  opponent: scripted+random  # experiment/quick.yaml [env=battle]
  env: {}
  zero_shot: []
  zero_shot_env: {}
  zero_shot_episodes: 4
  select: best  # experiment/quick.yaml [env=battle]
  select_by: worst  # command line
  validation_seed_offset: 20000
logger:
  backend: csv
  project: phalanx
  run_name: null
  group: null
  uri: null
seed: 1  # command line
device: auto
resume: null
opponent: self
opponent_mix: 0.5
opponent_schedule:  # experiment/quick.yaml [env=battle]
- from_frames: 80000
  opponent: self+scripted
  opponent_mix: 0.5
- from_frames: 200000
  opponent: self+scripted+random
  opponent_mix: 0.875
env_schedule: []
threads: 1  # command line
assist: none
preset: quick  # experiment/quick.yaml
sections: []
