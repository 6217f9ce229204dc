# @package _global_
# 12 against 12 on a 24x24 grid, 100 iterations of 8 episodes x 200 steps (160k frames),
# evaluated against the scripted bot. Learner settings of the DQN family:
# experiment_env_algo/quick_battle_<algo>.yaml.
# Training opponent: self-play alone (the default; seed 0, 80 iterations) wipes a random team
# but beats the scripted bot in 42% of the episodes; the measured recipe is a curriculum
# self -> scripted, two commands with the same preset:
#   phalanx train env=battle algo=dueling_ddqn experiment=quick train.stop_after_iterations=50
#   phalanx train resume=<that run> opponent=scripted train.stop_after_iterations=null
# (50 iterations = 80k frames of self-play, then 50 against the bot). Phase 2 with
# opponent=self+scripted (the bot in half of the sub-envs, self-play in the rest) won 1.00 and
# 1.00 against random, 0.92 and 0.42 against scripted (seeds 0, 1; 50 episodes each); from
# scratch, opponent=self+scripted stays passive (<= 0.08 against scripted at opponent_mix 0.5,
# 0.25, 0.125), so it is not the default.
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
