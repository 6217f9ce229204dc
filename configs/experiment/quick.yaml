# @package _global_
# Minutes on a 2-core CPU for every env and algorithm; the sections below size the envs and
# tune the learners (later sections win, the command line wins over all).
preset: quick
collector:
  num_envs: 8
  frames_per_batch: null
train:
  total_frames: 200000
  checkpoint_every: 10
eval:
  every: 10
  episodes: 8
  final_episodes: 32
sections:
  # The main job: random patterns of 30 landmarks, one agent per landmark, two-frame views.
  - when: {env: formation}
    values:
      env:
        height: 24
        width: 24
        shape: random
        n_agents: null
        n_landmarks: 30
        view_radius: 3
        max_steps: 100
        history: true
        # every agent earns as much for a fully covered pattern as for its own commit
        team_reward: 10.0
        # potential-based shaping toward the landmarks in view (the thesis's reward: 0 and 0)
        approach_reward: 2.0
        # a searching agent's step that ends where it started (a stay, a blocked move) costs 0.1:
        # MAPF-DQN's validation coverage 0.72 +- 0.02 -> 0.75 +- 0.01 (results/probe_none/idle)
        idle_reward: -0.1
      train:
        total_frames: 100000
      eval:
        # zero-shot on the thesis's five named shapes at 40x40, one agent per landmark
        zero_shot: [x, o, house, dolphin, mandala]
        # with 2 a learner's coverage of a shape moved by 0.02 on average, up to 0.11, from
        # its 16-episode value (results/fair_none, eval_<shape>16.json)
        zero_shot_episodes: 16
        zero_shot_env:
          height: 40
          width: 40
          n_agents: null
          n_landmarks: null
          max_steps: 200
  # Every formation learner bootstraps after 5 steps of reward: with the idle cost, MAPF-DQN's
  # validation coverage 0.76 +- 0.01 (results/probe_none/both); the same for every method.
  - when: {env: formation, family: [dqn, maddpg]}
    values:
      algo:
        n_step: 5
  # 12 against 12; self-play, then the scripted bot in half the sub-envs, then 4 scripted, 3
  # random and 1 self-play sub-envs of 8. At 160k frames (random from 140k) seeds won 0.16-0.88
  # against the scripted bot; at 320k with the random bot from 200k, 0.68-0.90 (with 0.75 of
  # the sub-envs to the bots; one seed 0.64 against random: results/battle_320k). The win rate
  # swings between evaluations late in training (a seed: 1.00 -> 0.38 within 32k frames), so
  # the run keeps the networks of its best evaluation against both bots on validation
  # episodes: every seed >= 0.99 against random and >= 0.82 against scripted in 200 test
  # episodes (results/battle_select; the last networks: 0.48-0.96, results/battle_mix7).
  - when: {env: battle}
    values:
      env:
        height: 24
        width: 24
        n_per_team: 12
        view_radius: 3
        max_steps: 200
      train:
        total_frames: 320000
      opponent_schedule:
        - from_frames: 80000
          opponent: self+scripted
        - from_frames: 200000
          opponent: self+scripted+random
          opponent_mix: 0.875
      eval:
        opponent: scripted+random
        episodes: 32
        select: best
  # The DQN family at CPU scale: a small memory, frequent targets, epsilon over half the budget.
  - when: {family: dqn}
    values:
      algo:
        learning_starts: 2000
        updates_per_batch: 20
        target_update_interval: 500
        buffer:
          capacity: 200000
          beta_frames: ${train.total_frames}
        exploration:
          anneal_frames: ${frac:${train.total_frames},0.5}
  # A team memory of 20,000 team transitions (600,000 agent steps at 30 agents); 16 steps of
  # 64 team transitions per batch replay as many agent transitions as mapf_dqn's 32 x 32 per
  # agent (replay ratio 1.28 at 30 agents).
  - when: {algo: centralized}
    values:
      algo:
        updates_per_batch: 16
        buffer:
          capacity: 20000
          batch_size: 64
  # Each agent's view encoded by the per-agent nets' MLP and pooled (5x faster than the CNN
  # encoder, 1.9 s against 9.3 s per iteration; results/tune_none). lr 1e-4 with a target every
  # 200 steps: bench/tune.py's pick on validation patterns under this preset (results/tune_preset,
  # 0.742 +- 0.039; the four candidates within 0.02, the earlier 5e-4 0.741).
  - when: {env: formation, algo: centralized}
    values:
      algo:
        network: pooled
        trunk: mlp
        lr: 0.0001
        target_update_interval: 200
  # Per-agent nets cost n times a shared one per step: many small minibatches instead.
  - when: {algo: mapf_dqn}
    values:
      algo:
        lr: 0.0001
        updates_per_batch: 32
        # bench/tune.py's pick on validation patterns under this preset (results/tune_preset:
        # 0.764 +- 0.008; the four candidates within 0.01)
        target_update_interval: 200
        buffer:
          batch_size: 32
  # One network shared by the team, otherwise MAPF-DQN's learner (discount, prioritized memory,
  # epsilon 0.5 -> 0.01) at its replay ratio: 240 x 128 = 32 x 32 x 30 agent transitions per
  # iteration; per-agent nets + the averaged target and each one's searched values differ.
  - when: {env: formation, algo: ddqn}
    values:
      algo:
        # bench/tune.py's pick on validation patterns (0.75 +- 0.02; the next 0.73, mapf_dqn's)
        lr: 0.0005
        gamma: 0.9
        updates_per_batch: 240
        # bench/tune.py's pick under this preset (results/tune_preset: 0.799 +- 0.042 against
        # 0.759 +- 0.023 for a target every 200 steps)
        target_update_interval: 1000
        buffer:
          kind: prioritized
          batch_size: 128
        exploration:
          kind: linear
          values: [0.5, 0.01]
  # The replay ratio of mapf_dqn and centralized (16 x 64 team transitions per batch); soft
  # target updates every step.
  - when: {algo: maddpg}
    values:
      algo:
        learning_starts: 2000
        updates_per_batch: 16
        # one actor learns from every agent's rows (per-agent actors see 1/30 of them each)
        share_actor_params: true
        # each agent's aligned view pooled over the team, not 30 stacked unaligned views
        critic: pooled
        critic_trunk: mlp
        # the critic alone first, so the actors do not follow an untrained critic
        critic_warmup: 500
        # bench/tune.py's pick on validation patterns under this preset (results/tune_preset:
        # 0.710 +- 0.046; the next 0.683, the same actor rate with tau 0.005)
        actor_lr: 0.001
        tau: 0.02
        buffer:
          capacity: 20000
          batch_size: 64
        exploration:
          anneal_frames: ${frac:${train.total_frames},0.5}
  # Battle needs a higher replay ratio and rate; epsilon over 160k frames whatever the budget.
  - when: {env: battle, algo: [dqn, ddqn, dueling_dqn, dueling_ddqn, ctdt]}
    values:
      algo:
        updates_per_batch: 100
        lr: 0.0005
        target_update_interval: 500
        exploration:
          anneal_frames: 160000
  # MAgent2's battle (300-step episodes, 12 a side at map 20): batches of 100 steps and one
  # update per 13 frames; with one per 120 (the DQN family's 20 per 2,400-frame episode batch)
  # a learner never attacks, since a missed attack costs more than a step.
  - when: {env: magent2_battle, family: dqn}
    values:
      collector:
        frames_per_batch: 800
      algo:
        updates_per_batch: 60
        lr: 0.0005
      train:
        total_frames: 80000
