# Formation bot: nearest visible free landmark, else explore (trains nothing).
defaults:
  - greedy_config
  - _self_
