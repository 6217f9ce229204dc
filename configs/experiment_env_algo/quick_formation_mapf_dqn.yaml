# @package _global_
# The main job: the exploring walk of quick_formation_dqn.yaml, with a memory (search): an
# agent that sees no free landmark it can reach inside its view (one behind a wall of committed
# agents counts as not seen) walks the shortest path, through the cells it remembers as open in
# this episode, to the nearest free landmark it remembers or the nearest cell it has never seen
# (phalanx.modules.greedy.ViewMemory; each agent plans on its own memory, nothing is shared).
# On the thin spirals the agents had stalled outside the outer loop, where the exploring walk
# never found the one gap into it.
# Measured (RESULTS.md, zero-shot 40x40, 200 steps, 8 episodes, seeds 0-2, spiral / spiral2 /
# letter_f / letter_e): explore 0.83 / 0.77 / 0.79 / 0.77; explore_unreachable
# 0.85 / 0.82 / 0.81 / 0.79; search: RESULTS.md (greedy bot 0.83 / 0.66 / 0.63 / 0.63).
# The other DQN-family learners keep `explore`, as they were measured.
defaults:
  - quick_formation_dqn
  - _self_
algo:
  exploration:
    empty_view: search
