# @package _global_
# Same learner settings as the DQN on the quick battle.
defaults:
  - quick_battle_dqn
  - _self_
