# @package _global_
# Main job: random shapes on a 24x24 grid (one agent per landmark), ~7 minutes here.
env:
  height: 24
  width: 24
  shape: random
  n_agents: null
  n_landmarks: 36
  view_radius: 3
  max_steps: 100
  history: true
train:
  total_frames: 200000
