env_name: magent2_battle
algo_name: random
env:
  map_size: 20  # command line
  max_cycles: 300
  minimap_mode: false
  parallel: false
  extra: {}
algo: {}
collector:
  num_envs: 8
  frames_per_batch: null
  num_workers: 1
train:
  total_frames: 200000  # experiment/quick.yaml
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
opponent: random  # command line
opponent_mix: 0.5
opponent_schedule: []
threads: 1  # command line
assist: none
preset: quick  # experiment/quick.yaml
sections: []
