env_name: formation
algo_name: mapf_dqn
env:
  height: 24  # env/formation.yaml
  width: 24  # env/formation.yaml
  n_agents: null
  n_landmarks: 30  # env/formation.yaml
  shape: random
  n_teams: 1
  view_radius: 3
  max_steps: 100
  obstacle_density: 0.0
  layout: null
  team_reward: 10.0  # env/formation.yaml
  approach_reward: 2.0  # env/formation.yaml
  idle_reward: -0.1  # env/formation.yaml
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
  lr: 0.0005  # algo/mapf_dqn.yaml
  gamma: 0.9
  n_step: 5  # algo/mapf_dqn.yaml
  target_update_interval: 200  # algo/mapf_dqn.yaml
  updates_per_batch: 32  # algo/mapf_dqn.yaml
  learning_starts: 2000  # algo/mapf_dqn.yaml
  max_grad_norm: 10.0
  buffer:
    kind: prioritized
    capacity: 200000  # algo/mapf_dqn.yaml
    batch_size: 32  # algo/mapf_dqn.yaml
    alpha: 0.6
    beta: 0.4
    beta_frames: 100000  # algo/mapf_dqn.yaml
    eps: 1.0e-06
    storage: auto
  exploration:
    kind: linear
    anneal_frames: 50000  # algo/mapf_dqn.yaml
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
  num_envs: 8
  frames_per_batch: null
  num_workers: 1
  backend: local
  ray_address: null
train:
  total_frames: 100000  # config.yaml
  checkpoint_every: 10
  stop_after_iterations: null
  clear_memory_each_episode: false
  final_replay: true
  progress: false  # config.yaml
  overwrite: false
eval:
  every: 10  # config.yaml
  episodes: 8
  final_episodes: 32  # config.yaml
  num_envs: null
  gif: false  # config.yaml
  gif_fps: 8
  seed_offset: 20000  # config.yaml
  opponent: null
  env: {}
  zero_shot: []
  zero_shot_env:
    height: 40  # config.yaml
    width: 40  # config.yaml
    n_agents: null  # config.yaml
    n_landmarks: null  # config.yaml
    max_steps: 200  # config.yaml
  zero_shot_episodes: 16  # config.yaml
  select: last
  validation_seed_offset: 20000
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
env_schedule: []
threads: 1  # config.yaml
assist: none
preset: quick  # config.yaml
sections: []
