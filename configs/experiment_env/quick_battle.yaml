# @package _global_
# 12 against 12 on a 24x24 grid, self-play (200 iterations of 8 episodes x 200 steps,
# ~3 s per iteration here with one thread); evaluated against the scripted bot.
env:
  height: 24
  width: 24
  n_per_team: 12
  view_radius: 3
  max_steps: 200
train:
  total_frames: 320000
eval:
  opponent: scripted
