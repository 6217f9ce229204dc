# @package _global_
# Main job: random patterns of 30 landmarks on a 24x24 grid, one agent per landmark, views of
# steps t and t-1, the team term (team_reward=10: the whole team earns per agent as much
# for covering every landmark as one commit) and the approach term (approach_reward=2: a
# potential-based shaping worth 2 for walking from the view's edge onto a landmark; it lifted
# zero-shot coverage by 0.03-0.22 over seeds 0-2, RESULTS.md).
# env.team_reward=0 env.approach_reward=0 is the thesis's reward. The DQN family also explores
# when nothing is in view here (experiment_env_algo/quick_formation_dqn.yaml).
# 125 iterations of 8 episodes x 100 steps: about 6 minutes of one CPU core for MAPF-DQN.
# At the end, zero-shot on the thesis's five named shapes (figures 5.9-5.10) at 40x40 with one
# agent per landmark (68 to 356 agents), 200 steps, 2 episodes each: eval_<shape>.json with the
# completion curve (coverage_by_step); about 1 CPU-minute more.
env:
  height: 24
  width: 24
  shape: random
  n_agents: null
  n_landmarks: 30
  view_radius: 3
  max_steps: 100
  history: true
  team_reward: 10.0
  approach_reward: 2.0
train:
  total_frames: 100000
eval:
  zero_shot: [x, o, house, dolphin, mandala]
  zero_shot_episodes: 2
  zero_shot_env:
    height: 40
    width: 40
    n_agents: null
    n_landmarks: null
    max_steps: 200
