# Formation bot: nearest visible free landmark, else explore (trains nothing).
defaults:
  - greedy_config
  - _self_

# true: only landmarks a path inside the view leads to count (the others as not seen).
reachable_only: false
