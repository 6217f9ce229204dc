# @package _global_
# Main job: random patterns of 30 landmarks on a 24x24 grid, one agent per landmark
# (150 iterations of 8 episodes x 100 steps; ~3-4 s per iteration here with one thread).
env:
  height: 24
  width: 24
  shape: random
  n_agents: null
  n_landmarks: 30
  view_radius: 3
  max_steps: 100
  history: true
train:
  total_frames: 120000
