env_name: formation
algo_name: mapf_dqn
env:
  height: 40  # env/formation.yaml
  width: 40  # env/formation.yaml
  n_agents: null
  n_landmarks: 80  # env/formation.yaml
  shape: random
  n_teams: 1
  view_radius: 3
  max_steps: 150  # env/formation.yaml
  obstacle_density: 0.0
  layout: null
  team_reward: 10.0  # env/formation.yaml
  approach_reward: 2.0  # env/formation.yaml
  success_threshold: 0.85
  history: true  # env/formation.yaml
  history_frames: 2
  memory: false
algo:
  mode: per_agent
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
  sequence_length: 0
  burn_in: 0
  lr: 0.0001
  gamma: 0.9
  target_update_interval: 500  # experiment/scale.yaml [family=dqn]
  updates_per_batch: 24  # experiment/scale.yaml [family=dqn]
  learning_starts: 2000  # experiment/scale.yaml [family=dqn]
  max_grad_norm: 10.0
  buffer:
    kind: prioritized
    capacity: 2000000  # experiment/scale.yaml [family=dqn]
    batch_size: 32  # experiment/scale.yaml [family=dqn]
    alpha: 0.6
    beta: 0.4
    beta_frames: 340000  # experiment/scale.yaml [family=dqn]
    eps: 1.0e-06
    storage: auto
  exploration:
    kind: linear
    anneal_frames: 170000  # experiment/scale.yaml [family=dqn]
    fractions:
    - 0.0
    - 0.1
    - 0.3
    - 0.6
    - 1.0
    values:
    - 0.5
    - 0.01
    eval_epsilon: 0.0
  identical_init: true
  extra_agents: modulo
collector:
  num_envs: 4  # config.yaml
  frames_per_batch: null
  num_workers: 1
  backend: local
  ray_address: null
train:
  total_frames: 340000  # config.yaml
  checkpoint_every: 10
  stop_after_iterations: null
  clear_memory_each_episode: false
  final_replay: true
  progress: false  # command line
  overwrite: false
eval:
  every: 0  # config.yaml
  episodes: 2  # config.yaml
  final_episodes: 2  # config.yaml
  num_envs: 2  # config.yaml
  gif: true
  gif_fps: 8
  seed_offset: 10000
  opponent: null
  env:
    shape: x  # config.yaml
    n_landmarks: null  # config.yaml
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
env_schedule:  # config.yaml
- from_frames: 200000
  env:
    height: 80
    width: 80
    n_landmarks: 200
    max_steps: 250
  updates_per_batch: 100
- from_frames: 300000
  env:
    height: 150
    width: 150
    n_landmarks: 532
    max_steps: 500
  updates_per_batch: 532
threads: 1  # command line
assist: none
preset: scale  # config.yaml
sections: []
