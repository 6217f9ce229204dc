# @package _global_
# Quick formation, DQN family (mapf_dqn, centralized and the shared dqn/ddqn/dueling_*): every
# agent that neither stands on nor sees a free landmark takes the greedy bot's exploring walk
# (algo.exploration.empty_view=explore; the Q-policy decides whenever a landmark is in view), in
# training and in evaluation. Issue 3's lesson (2): on unseen shapes the learners stalled with
# nothing in view. Measured (RESULTS.md, zero-shot 40x40, 200 steps, 8 episodes, seeds 0-2,
# spiral / spiral2 / letter_f / letter_e): mapf_dqn 0.74 / 0.56 / 0.47 / 0.49 without it,
# 0.81 / 0.61 / 0.56 / 0.55 with it; shared ddqn 0.78 / 0.66 / 0.70 / 0.75 without it,
# 0.85 / 0.78 / 0.83 / 0.81 with it. algo.exploration.empty_view=policy turns it off.
algo:
  exploration:
    empty_view: explore
