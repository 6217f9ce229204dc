env_name: formation
algo_name: greedy
env:
  height: 24  # experiment/quick.yaml [env=formation]
  width: 24  # experiment/quick.yaml [env=formation]
  n_agents: null
  n_landmarks: 30  # experiment/quick.yaml [env=formation]
  shape: random
  n_teams: 2  # command line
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
algo:
  reachable_only: false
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
  every: 10  # config.yaml
  episodes: 8
  final_episodes: 32  # config.yaml
  num_envs: null
  gif: true
  gif_fps: 8
  seed_offset: 10000
  opponent: null
  env: {}
  zero_shot: []
  zero_shot_env:
    height: 40  # experiment/quick.yaml [env=formation]
    width: 40  # experiment/quick.yaml [env=formation]
    n_agents: null  # experiment/quick.yaml [env=formation]
    n_landmarks: null  # experiment/quick.yaml [env=formation]
    max_steps: 200  # experiment/quick.yaml [env=formation]
  zero_shot_episodes: 2  # experiment/quick.yaml [env=formation]
logger:
  backend: csv
  project: phalanx
  run_name: null
  group: /work/runs/s11/teams_bots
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
preset: quick  # config.yaml
sections: []
