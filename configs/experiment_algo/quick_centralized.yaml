# @package _global_
# Centralized baseline at CPU scale: the DQN family's quick settings; a team memory of 20,000
# team transitions (= 600,000 agent steps at 30 agents, ~0.4 GB; the DQN default 200,000 would be 4 GB).
defaults:
  - quick_dqn
  - _self_
algo:
  buffer:
    capacity: 20000
