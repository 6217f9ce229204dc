# The tuning spaces of bench/tune.py: the same number of candidates (here 2 x 2) for every
# learner, over the values that set its learning speed and its target's pace.
spaces:
  dqn: &dqn
    algo.lr: [0.0001, 0.0005]
    algo.target_update_interval: [200, 1000]
  ddqn: *dqn
  dueling_dqn: *dqn
  dueling_ddqn: *dqn
  ctdt: *dqn
  mapf_dqn: *dqn
  centralized: *dqn
  # MADDPG's rates are the actor's and the critic's; its soft target moves by tau per step
  maddpg:
    algo.actor_lr: [0.0001, 0.001]
    algo.tau: [0.005, 0.02]
