# @package _global_
# 12 against 12 on a 24x24 grid, 100 iterations of 8 episodes x 200 steps (160k frames),
# evaluated against the scripted bot. Learner settings of the DQN family:
# experiment_env_algo/quick_battle_<algo>.yaml.
# Training opponent: self-play alone (the default; seed 0, 80 iterations) wipes a random team
# but beats the scripted bot in 42% of the episodes; the measured recipe is a curriculum
# self -> scripted, two commands with the same preset:
#   phalanx train env=battle algo=dueling_ddqn experiment=quick train.stop_after_iterations=50
#   phalanx train resume=<that run> opponent=scripted train.stop_after_iterations=null
# (50 iterations = 80k frames of self-play, then 50 against the bot).
env:
  height: 24
  width: 24
  n_per_team: 12
  view_radius: 3
  max_steps: 200
train:
  total_frames: 160000
eval:
  opponent: scripted
