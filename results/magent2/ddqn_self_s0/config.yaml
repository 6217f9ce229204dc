env_name: magent2_battle
algo_name: ddqn
env:
  map_size: 20  # command line
  max_cycles: 300
  minimap_mode: false
  parallel: false
  extra: {}
algo:
  mode: shared
  trunk: mlp
  hidden_sizes:
  - 256
  - 256
  channels:
  - 32
  - 32
  double_dqn: true
  dueling: false
  recurrent: false
  lr: 0.0005  # experiment/quick.yaml [env=magent2_battle, family=dqn]
  gamma: 0.99
  target_update_interval: 500  # experiment/quick.yaml [family=dqn]
  updates_per_batch: 60  # experiment/quick.yaml [env=magent2_battle, family=dqn]
  learning_starts: 2000  # experiment/quick.yaml [family=dqn]
  max_grad_norm: 10.0
  buffer:
    kind: uniform
    capacity: 200000  # experiment/quick.yaml [family=dqn]
    batch_size: 128
    alpha: 0.6
    beta: 0.4
    beta_frames: 80000  # experiment/quick.yaml [family=dqn]
    eps: 1.0e-06
    storage: auto
  exploration:
    kind: piecewise
    anneal_frames: 40000  # experiment/quick.yaml [family=dqn]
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
  frames_per_batch: 800  # experiment/quick.yaml [env=magent2_battle, family=dqn]
  num_workers: 1
train:
  total_frames: 80000  # experiment/quick.yaml [env=magent2_battle, family=dqn]
  checkpoint_every: 10
  stop_after_iterations: null
  clear_memory_each_episode: false
  final_replay: true
  progress: false  # command line
  overwrite: false
eval:
  every: 10  # experiment/quick.yaml
  episodes: 8
  final_episodes: 32  # experiment/quick.yaml
  num_envs: null
  gif: true
  gif_fps: 8
  seed_offset: 10000
  opponent: random  # command line
  env: {}
  zero_shot: []
  zero_shot_env: {}
  zero_shot_episodes: 4
logger:
  backend: csv
  project: phalanx
  run_name: null
  group: null
  uri: null
seed: 0
device: auto
resume: null
opponent: self
opponent_mix: 0.5
opponent_schedule: []
threads: 1  # command line
assist: none
preset: quick  # experiment/quick.yaml
sections: []
