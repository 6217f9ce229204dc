# @package _global_
# The main job: the exploring walk of quick_formation_dqn.yaml, which here also takes over when
# the free landmarks an agent sees are cut off from it inside its view (explore_unreachable: a
# landmark behind a wall of committed agents, reachable only the long way round, counts as not
# seen). On the thin spirals the agents pressed against such walls until the episode ended.
# Measured (RESULTS.md, zero-shot 40x40, 200 steps, 8 episodes, seeds 0-2, spiral / spiral2 /
# letter_f / letter_e): explore 0.83 / 0.77 / 0.79 / 0.77; explore_unreachable
# 0.85 / 0.82 / 0.81 / 0.79 (greedy bot 0.83 / 0.66 / 0.63 / 0.63). The other DQN-family
# learners keep `explore`, as they were measured.
defaults:
  - quick_formation_dqn
  - _self_
algo:
  exploration:
    empty_view: explore_unreachable
