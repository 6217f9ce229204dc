defaults:
  - formation_config
  - _self_

height: 20
width: 20
n_agents: null
n_landmarks: null
shape: random
n_teams: 1
view_radius: 3
max_steps: 100
obstacle_density: 0.0
layout: null
team_reward: 0.0
approach_reward: 0.0
idle_reward: 0.0
success_threshold: 0.85
history: false
history_frames: 2
memory: false
position_features: true
