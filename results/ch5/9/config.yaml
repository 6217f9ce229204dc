env_name: formation
algo_name: greedy
env:
  height: 24
  width: 24
  n_agents: null
  n_landmarks: 30
  shape: random
  n_teams: 1
  view_radius: 3
  max_steps: 100
  obstacle_density: 0.0
  layout: null
  team_reward: 10.0
  approach_reward: 2.0
  success_threshold: 0.85
  history: true
  history_frames: 2
algo:
  reachable_only: false
  search: false
collector:
  num_envs: 8
  frames_per_batch: null
train:
  total_frames: 100000
  checkpoint_every: 10
  stop_after_iterations: null
  clear_memory_each_episode: false
  final_replay: true
  progress: true
eval:
  every: 10
  episodes: 8
  final_episodes: 32
  num_envs: null
  gif: true
  gif_fps: 8
  seed_offset: 10000
  opponent: null
  env: {}
  zero_shot:
  - x
  - o
  - house
  - dolphin
  - mandala
  zero_shot_env:
    height: 40
    width: 40
    n_agents: null
    n_landmarks: null
    max_steps: 200
  zero_shot_episodes: 2
logger:
  backend: csv
  project: phalanx
seed: 0
device: auto
resume: null
opponent: self
opponent_mix: 0.5
opponent_schedule: []
threads: null
