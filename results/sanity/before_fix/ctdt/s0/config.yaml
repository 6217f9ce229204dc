env_name: formation
algo_name: ctdt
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
  mode: joint
  trunk: cnn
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
  gamma: 0.9  # algo/ctdt.yaml
  n_step: 1
  target_update_interval: 200  # algo/ctdt.yaml
  updates_per_batch: 8  # algo/ctdt.yaml
  learning_starts: 500  # algo/ctdt.yaml
  max_grad_norm: 10.0
  buffer:
    kind: prioritized
    capacity: 20000  # algo/ctdt.yaml
    batch_size: 64  # algo/ctdt.yaml
    alpha: 0.6
    beta: 0.4
    beta_frames: 24000  # algo/ctdt.yaml
    eps: 1.0e-06
    storage: auto
  exploration:
    kind: linear  # algo/ctdt.yaml
    anneal_frames: 12000  # algo/ctdt.yaml
    fractions:
    - 0.0
    - 0.1
    - 0.3
    - 0.6
    - 1.0
    values:  # algo/ctdt.yaml
    - 1.0
    - 0.05
    eval_epsilon: 0.0
  finetune: lstsq
  finetune_lr: 0.001
  finetune_steps: 32
collector:
  num_envs: 8
  frames_per_batch: null
  num_workers: 1
  backend: local
  ray_address: null
train:
  total_frames: 24000  # experiment/sanity.yaml
  checkpoint_every: 50  # experiment/sanity.yaml
  stop_after_iterations: null
  clear_memory_each_episode: false
  final_replay: true
  progress: false  # config.yaml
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
threads: null
assist: none
preset: sanity  # experiment/sanity.yaml
sections: []
