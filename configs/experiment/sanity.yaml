# @package _global_
# A tiny formation (6x6, 2 agents, 2 landmarks, 20 steps) on which every learner should come
# close to the greedy bot within a few CPU minutes: a check that learning works at all.
defaults:
  - override /env: formation

preset: sanity
env:
  height: 6
  width: 6
  shape: random
  n_agents: null
  n_landmarks: 2
  view_radius: 2
  max_steps: 20
  # the quick preset's formation reward: the team term and the approach shaping (with the
  # thesis's reward alone, +10 per commit and -0.05 per step, and a discount of 0.99, the DQN
  # variants without Double DQN ended at random's coverage: "stay" off a landmark and a step
  # off it were within noise of the best action)
  team_reward: 10.0
  approach_reward: 2.0
collector:
  num_envs: 8
  frames_per_batch: null
train:
  # 48,000 frames: at 24,000 every learner passed but ctdt's decentralized test phase (0.75,
  # its joint network's curves still rising at the end); at 48,000 it covers 0.88
  total_frames: 48000
  checkpoint_every: 50
eval:
  # the networks of the best periodic evaluation on validation episodes: maddpg's last
  # networks (pooled critic) swing late in training (docs/baselines.md, sanity checks)
  select: best
  every: 25
  episodes: 32
  final_episodes: 64
  gif: false
sections:
  # Small memories and frequent targets, epsilon over half the budget, every learner alike;
  # the discount of the thesis's chapter 5 (0.9) for every learner, as mapf_dqn, centralized
  # and maddpg have it by default. The rates: the best of 1e-3, 3e-4 and 1e-4 on these seeds
  # (docs/baselines.md); at 1e-3 the DQN family had seeds that learned, then unlearned.
  - when: {family: dqn}
    values:
      algo:
        lr: 0.0003
        gamma: 0.9
        learning_starts: 500
        updates_per_batch: 8
        target_update_interval: 200
        buffer:
          capacity: 20000
          batch_size: 64
          beta_frames: ${train.total_frames}
        exploration:
          kind: linear
          anneal_frames: ${frac:${train.total_frames},0.5}
          values: [1.0, 0.05]
  # The joint networks (the team's views stacked: twice the input) slower still: at 1e-3
  # centralized and ctdt covered 0.9 at epsilon 0.1, then fell to 0.5 (ctdt's test phase to
  # 0.0) as epsilon reached its floor, at 3e-4 one seed of three did.
  - when: {algo: [centralized, ctdt]}
    values:
      algo:
        lr: 0.0001
  # The same memory, steps and rate; one actor and the pooled critic, as the quick preset.
  - when: {algo: maddpg}
    values:
      algo:
        actor_lr: 0.001
        # the critic at 3e-4 (1e-3: seeds at 0.50-0.84; both rates at 3e-4: 0.70-0.81)
        critic_lr: 0.0003
        gamma: 0.9
        share_actor_params: true
        critic: pooled
        critic_trunk: mlp
        learning_starts: 500
        updates_per_batch: 8
        buffer:
          capacity: 20000
          batch_size: 64
        exploration:
          kind: linear
          anneal_frames: ${frac:${train.total_frames},0.5}
          values: [1.0, 0.05]
