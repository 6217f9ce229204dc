# @package _global_
# 12 against 12 on a 24x24 grid, 100 iterations of 8 episodes x 200 steps (160k frames),
# evaluated against the scripted bot. Learner settings of the DQN family:
# experiment_env_algo/quick_battle_<algo>.yaml.
# Training opponent: a curriculum in one command (opponent_schedule): self-play for 80k frames
# (50 iterations), then opponent=self+scripted (the scripted bot in half of the sub-envs,
# self-play in the rest), from 140k frames self+scripted+random (below). Measured in issue 3
# with dueling_ddqn: self-play alone (seed 0, 80 iterations) wipes a random team but beats the
# scripted bot in 42% of the episodes; self -> scripted (two commands) won 0.77 +- 0.26
# against random and 0.65 +- 0.24 against scripted (5 seeds); self -> self+scripted 1.00 and
# 1.00 against random, 0.92 and 0.42 against scripted (seeds 0, 1). From scratch,
# self+scripted stays passive (<= 0.08 against scripted at opponent_mix 0.5, 0.25, 0.125).
# opponent_schedule=[] = self-play only.
# That two-phase curriculum (dueling_ddqn, seeds 0-4, 50 episodes): 0.91 +- 0.19 wins against
# random (one seed 0.56, the others 0.98-1.00) and 0.70 +- 0.22 against scripted (RESULTS.md).
# With self+scripted+random at opponent_mix 0.75 from 80k instead: 1.00 +- 0.00 and
# 0.58 +- 0.25 (same seeds); adding random opponents costs wins against the bot.
# This preset: the two phases, then self+scripted+random at mix 0.75 for the last 20k frames
# (3 of the 8 sub-envs scripted, 3 random, 2 self-play), which cures the passive seed without
# the long random phase: 0.99 +- 0.03 against random and 0.63 +- 0.30 against scripted (same
# seeds; per seed 1.00 / 1.00 / 1.00 / 0.94 / 1.00 and 0.88 / 0.16 / 0.82 / 0.50 / 0.78).
env:
  height: 24
  width: 24
  n_per_team: 12
  view_radius: 3
  max_steps: 200
train:
  total_frames: 160000
opponent_schedule:
  - from_frames: 80000
    opponent: self+scripted
  - from_frames: 140000
    opponent: self+scripted+random
    opponent_mix: 0.75
eval:
  opponent: scripted
