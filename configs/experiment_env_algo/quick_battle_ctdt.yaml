# @package _global_
# Same learner settings as the DQN on the quick battle (the CTDT variant comparison of table 4.2
# keeps every method on one set of settings).
defaults:
  - quick_battle_dqn
  - _self_
