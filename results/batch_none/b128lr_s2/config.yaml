env_name: formation
algo_name: mapf_dqn
env:
  height: 24  # experiment/quick.yaml [env=formation]
  width: 24  # experiment/quick.yaml [env=formation]
  n_agents: null
  n_landmarks: 30  # experiment/quick.yaml [env=formation]
  shape: random
  n_teams: 1
  view_radius: 3
  max_steps: 100
  obstacle_density: 0.0
  layout: null
  team_reward: 10.0  # experiment/quick.yaml [env=formation]
  approach_reward: 2.0  # experiment/quick.yaml [env=formation]
  idle_reward: -0.1  # experiment/quick.yaml [env=formation]
  success_threshold: 0.85
  history: true  # experiment/quick.yaml [env=formation]
  history_frames: 2
  memory: false
  position_features: true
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
  lr: 0.0004  # command line
  gamma: 0.9
  n_step: 5  # experiment/quick.yaml [env=formation, family=dqn|maddpg]
  target_update_interval: 50  # command line
  updates_per_batch: 8  # command line
  learning_starts: 2000  # experiment/quick.yaml [family=dqn]
  max_grad_norm: 10.0
  buffer:
    kind: prioritized
    capacity: 200000  # experiment/quick.yaml [family=dqn]
    batch_size: 128
    alpha: 0.6
    beta: 0.4
    beta_frames: 100000  # experiment/quick.yaml [family=dqn]
    eps: 1.0e-06
    storage: auto
  exploration:
    kind: linear
    anneal_frames: 50000  # experiment/quick.yaml [family=dqn]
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
  test_network: own
  consensus: 0.0
collector:
  num_envs: 8
  frames_per_batch: null
  num_workers: 1
  backend: local
  ray_address: null
train:
  total_frames: 100000  # experiment/quick.yaml [env=formation]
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
  opponent: null
  env: {}
  zero_shot:  # experiment/quick.yaml [env=formation]
  - x
  - o
  - house
  - dolphin
  - mandala
  zero_shot_env:
    height: 40  # experiment/quick.yaml [env=formation]
    width: 40  # experiment/quick.yaml [env=formation]
    n_agents: null  # experiment/quick.yaml [env=formation]
    n_landmarks: null  # experiment/quick.yaml [env=formation]
    max_steps: 200  # experiment/quick.yaml [env=formation]
  zero_shot_episodes: 16  # experiment/quick.yaml [env=formation]
  select: last
  select_by: pooled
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
preset: quick  # experiment/quick.yaml
sections: []
