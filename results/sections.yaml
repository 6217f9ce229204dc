# The sections of RESULTS.md: `phalanx report results/ --markdown > RESULTS.md`.
# Each section: title, folders (folders or glob patterns under results/), text (what the table
# shows), and optionally fields (final-evaluation fields), tags (eval_<tag>.json columns),
# tag_fields (the fields of each tag; default its main one), against (the config key the rows
# are laid out by), algos (row order; default learners by name, then the bots), settings
# (config keys printed with their values), yardsticks (bench/zero_shot.py output whose bot rows
# join the table), bench (bench/zero_shot.py output that the learner rows' zero-shot columns
# are read from, for the folders holding it), tracks (a config key, e.g. assist: one table per
# value, `none` first).
title: Results
intro: >-
  What Phalanx's learners reach at CPU scale on its two environments, pattern formation
  (teams of agents take the landmarks of a pattern) and battle (two teams fight), next to
  hand-written bots (`greedy`, `scripted`) and a random policy (`random`), none of which
  trains. Formation runs made before a fix of the env's last reward stored every episode's
  last reward as 0 in training (results/README.md): the first formation section, its
  epsilon-greedy evaluation, MAPF-DQN's mean network and its probes (the X and the O, the
  minibatch and consensus), the agents' behaviour, the choice of the last or the best
  networks, the view radius and the several teams after the fix (their titles say so), the
  sanity task and the per-action critic's probe are made after the fix, the other formation
  tables before it.
sections:
  - title: "Pattern formation: MAPF-DQN against the baselines, two tracks"
    folders: [fair_none_after_fix, fair_none/bots, fair_search_after_fix, fair_search/bots]
    tracks: assist
    text: >-
      The chapter-5 comparison under one protocol (docs/comparisons.md): every method trained
      with the formation quick preset on random patterns of 30 landmarks at 24x24, the same
      env, views, reward terms, frame budget and replay ratio (1.28 agent transitions drawn
      per agent transition collected), evaluated on unseen random patterns of the training
      size, then zero-shot on the thesis's five shapes (drawn with its landmark counts at
      150x150, scaled to 40x40) and, on the headline track, on its 150x150 X (532 agents, 500
      steps, `tag=x150`; with the `search` assist one such episode takes minutes of one core),
      one agent per landmark. The first table is the headline: the learned policies alone
      (`assist=none`), next to the greedy bot, a hand-written yardstick. In the second every
      method, the random policy and the greedy bot included, walks planned paths through its
      own memory of the episode when it sees no free landmark (`assist=search`). `mapf_dqn`
      gives each agent its own network, with one shared replay memory and an averaged target
      network; `ddqn` is the same learner (discount, prioritized memory, exploration, replay
      ratio) with one network shared by the team, so the two differ in the per-agent networks,
      the averaged target and the rate and target pace each one's search picked; `centralized`
      is one network per team over each agent's own view encoded and pooled over the team;
      `maddpg` has one shared Gumbel-softmax actor and a critic pooled over the agents' views,
      trained alone for its first 500 steps. Every learner has, on both tracks, the rate and
      target pace that the equal search under today's preset selected on validation episodes
      (the tuning sections), bootstraps after five steps of reward (`algo.n_step=5`), and
      every method's searching agents pay 0.1 for a step that ends where it began
      (`env.idle_reward=-0.1`; the validation probes section). The learners' runs are made
      after the fix of the env's last reward (results/README.md); the next section holds the
      same comparison before it. Coverage is the fraction of the landmarks taken by an agent
      at the episode end; success, the share of episodes whose coverage reaches
      `env.success_threshold`. The 40x40 columns are 16 episodes per run (`tag=<shape>16`), the
      150x150 X one. On the headline track `mapf_dqn` covers more than the greedy bot on the
      house, the dolphin (0.77 against 0.73) and the 150x150 X (0.71 against 0.63), as much
      on the mandala (0.49), and less on the X (0.83 against 0.86) and the O (0.88 against
      0.91). `ddqn`, one network shared by the team, covers more than the bot on the X (0.90)
      and the dolphin (0.76), as much on the O, the house and the mandala, and less on the
      150x150 X (0.61): between per-agent networks with the averaged target and one shared
      network, the shared one covers 0.07 more of the X and 0.03 more of the O, the per-agent
      ones 0.02 more of the house, 0.01 more of the dolphin and 0.10 more of the 150x150 X.
      Against the episode step (docs/figures/ch5_completion.png) `mapf_dqn` takes most of its
      landmarks sooner than the bot (at step 50 of the X 0.78, the bot 0.70) and then levels
      off while the bot still climbs: the bot passes it after 132 steps of the X and 125 of the
      O; `ddqn` stays above the bot on both all the way. `centralized` covers at least random
      + 0.2 on every shape but the mandala (the house by a margin of 0.02), `maddpg` on the
      X, the O and the dolphin, not on the house (0.645 against 0.651) or the mandala; on the mandala no
      method, the bot included at 0.49, reaches random + 0.2 (0.63) in 200 steps.
      With the `search` assist every learner covers 0.98 of the X and 0.99 of the O, the
      greedy bot 0.97 and 0.99; `mapf_dqn` leads on the house, the dolphin and the mandala
      (0.72, 0.86, 0.53; the bot 0.69, 0.79, 0.49, the other learners 0.69-0.70, 0.80-0.84,
      0.50-0.52), so on this track the per-agent networks with the averaged target cover more
      than one shared network on those three shapes (`ddqn` 0.69, 0.80, 0.50). The random
      policy with the same assist covers 0.55 of the mandala, more than every method: there
      the assist, not the policy, does the work.
    algos: [mapf_dqn, ddqn, centralized, maddpg, greedy, random]
    fields: [coverage, success_rate, return]
    tags: [x16, o16, house16, dolphin16, mandala16, x150]
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.max_steps,
               env.team_reward, env.approach_reward, env.idle_reward, env.success_threshold,
               algo.n_step, train.total_frames]

  - title: "Pattern formation: an epsilon-greedy evaluation tuned on validation patterns, no assist"
    folders: [eval_epsilon_none, fair_none/bots]
    text: >-
      The headline's learner runs (the first section's, the same trainings) replayed with an
      epsilon-greedy evaluation: each agent takes a uniform random action with probability
      `algo.exploration.eval_epsilon` at each step, otherwise its network's choice, so no
      rule chooses the moves. The epsilon was tuned alike for every learner by
      `bench/eval_epsilon.py`: 32 validation episodes of the training distribution per run
      (`seed + 20000`, no test shape) at each of 0, 0.01, 0.03, 0.1, 0.2 and 0.3 (the
      `val_eps*` columns), the best mean over seeds 0-2 picked. The picks: `mapf_dqn` 0.03
      (0.764 ± 0.016 at 0 to 0.780 ± 0.012), `ddqn` 0.01 (0.780 ± 0.010 to 0.783 ± 0.015),
      `centralized` 0.2 (0.729 ± 0.015 to 0.748 ± 0.027), `maddpg` 0.2 (0.703 ± 0.023 to
      0.721 ± 0.019). The shape columns are each learner's pick, played on the first section's
      episodes; the bots are its bots. Against its greedy evaluation (the first section)
      `mapf_dqn` covers 0.01 more of the X (0.84, the greedy bot 0.86), as much of the O
      (0.89, the bot 0.91), 0.01 more of the house, the dolphin and the 150x150 X, and 0.06
      more of the mandala (0.55, the bot 0.50): still below the bot on the X and the O.
      `ddqn` moves by at most 0.005; `centralized` gains up to 0.02 (the O), `maddpg` 0.01-0.03,
      which takes it above random + 0.2 on the house (0.66 against 0.65), so with this
      evaluation `maddpg` reaches random + 0.2 on every shape but the mandala, where no
      method does. The presets keep a greedy evaluation (`eval_epsilon: 0`): every validation
      gain is within about one standard deviation over seeds. Commands: `python
      bench/eval_epsilon.py <runs> --set eval.select=last`, then `phalanx evaluate <run>
      algo.exploration.eval_epsilon=<pick>` with the first section's shape overrides.
    algos: [mapf_dqn, ddqn, centralized, maddpg, greedy, random]
    fields: []
    tags: [val_eps0, val_eps0p01, val_eps0p03, val_eps0p1, val_eps0p2, val_eps0p3, x16, o16,
           house16, dolphin16, mandala16, x150]
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.max_steps,
               env.idle_reward, algo.n_step, train.total_frames]

  - title: "Pattern formation: MAPF-DQN's agents on the mean network, no assist"
    folders: ["fair_none_after_fix/mapf_dqn_*"]
    text: >-
      The headline's `mapf_dqn` runs (trained with 30 agents, one network each) evaluated
      again, the same trainings and episodes, with two other ways of using the mean of the 30
      networks, the network the averaged target is made of (eq. 5.1). Beyond the trained team:
      on the zero-shot shapes, which have more agents, agent `i` acts with network `i mod 30`
      (`algo.extra_agents=modulo`, the default; the first section's columns) or, beyond the
      first 30, with the mean network (`algo.extra_agents=mean`, the `_mean` columns). Every
      agent: `algo.test_network=mean` makes all of them, however many, act with the mean
      network, each on its own view (the `_meannet` columns); `val_own` and `val_mean` are 32
      validation episodes of the training distribution (`seed + 20000`, 30 agents) with each
      agent's own network and with the mean one. The extra agents on the mean network cover
      0.02 more of the X, 0.015 less of the mandala and 0.03 less of the 150x150 X, and the
      same elsewhere (within 0.005). Every agent on the mean network covers more of the X
      (0.87 against 0.83, above the greedy bot's 0.86, on two seeds 0.90 and 0.92, the third
      0.78 as with its own networks), as much of the O (0.89 against 0.88, below the bot's
      0.91), the house, the dolphin and the mandala (within 0.015), and less of the 150x150 X
      (0.68 against 0.71) and of the validation patterns (0.749 against 0.764): blind agents
      on the mean network go straight on more often. Neither is chosen: the validation
      patterns, the only ones a choice may look at, favour each agent's own network (and
      their teams are the trained size, where `extra_agents` plays no part), so the defaults
      stay `own` and `modulo`. Commands: `phalanx evaluate <run> algo.test_network=mean ...
      tag=x16_meannet` (or `algo.extra_agents=mean ... tag=x16_mean`) with the first
      section's shape overrides; `phalanx evaluate <run> eval.seed_offset=20000 episodes=32
      algo.test_network=<own|mean> tag=val_<own|mean>`.
    algos: [mapf_dqn]
    fields: []
    tags: [val_own, val_mean, x16, x16_mean, x16_meannet, o16, o16_mean, o16_meannet, house16,
           house16_mean, house16_meannet, dolphin16, dolphin16_mean, dolphin16_meannet,
           mandala16, mandala16_mean, mandala16_meannet, x150, x150_mean, x150_meannet]
    settings: [env.height, env.width, env.n_landmarks, env.max_steps, train.total_frames]

  - title: "Pattern formation: MAPF-DQN below the greedy bot on the X and the O, probes, no assist"
    folders: ["fair_none_after_fix/mapf_dqn_*", budget_none, nopos_none]
    text: >-
      The headline's `mapf_dqn` (the first row: 100,000 frames, each agent told its position
      among its features) next to the same learner trained with twice the frames
      (`train.total_frames=200000`, exploration and the importance weights' schedule
      stretched with it) and without the position features (`env.position_features=false`:
      the features' row / H and col / W are 0), seeds 0-2, evaluated like the first section
      (`val_own`: 32 validation episodes of the training distribution, `seed + 20000`; the
      shapes 16 episodes each, at the end of training). Twice the frames does not lift the
      late-episode plateau of the first section's completion curves: validation 0.766
      against 0.764, the X 0.84 against 0.83, the O 0.87 against 0.88, and less of the
      dolphin (0.74 against 0.77) and of the 150x150 X (0.65 against 0.71). Without its
      position an agent does far worse on every shape but the mandala (the X 0.69, the O 0.77,
      the 150x150 X 0.52) and on validation (0.746): the position features are part of how
      the agents spread out, not the cause of the circuits.
    algos: [mapf_dqn]
    fields: [coverage]
    tags: [val_own, x, o, house, dolphin, mandala, x150]
    settings: [train.total_frames, env.position_features, algo.buffer.batch_size,
               algo.updates_per_batch, algo.target_update_interval]

  - title: "Pattern formation: MAPF-DQN's minibatch and its networks' consensus, probes, no assist"
    folders: ["fair_none_after_fix/mapf_dqn_*", batch_none]
    text: >-
      The headline's `mapf_dqn` (the first row of each kind: minibatches of 32 per agent, 32
      optimizer steps per batch of 800 frames, a target every 200 steps, the rate 1e-4) next
      to the same learner at the same replay ratio with larger minibatches and fewer steps
      (64 x 16 and 128 x 8, the target every 100 and 50 steps, so at the same pace in frames),
      at the same rate or at a rate grown with the minibatch (2e-4 and 4e-4), and with its
      agents' networks pulled toward their mean (`algo.consensus=c`: at every target update
      each network moves the share `c` of the way to the agents' mean), seeds 0-2, evaluated
      like the previous section. At the same rate the larger minibatches lose coverage
      everywhere (validation 0.71 and 0.68 against 0.76): half or a quarter of the gradient
      steps at the same step size learn less. With the rate doubled, 64 x 16 is level on
      validation (0.766 ± 0.009 against 0.764 ± 0.016), the X, the house and the dolphin,
      0.02 lower on the O, and higher on the mandala (0.53 against 0.49) and the 150x150 X
      (0.75 ± 0.03 against 0.71 ± 0.08); its main job runs 1.16-1.22x the agent transitions
      per CPU second (`bench/results/train_batch64.jsonl`, docs/benchmarks.md). 128 x 8 at 4e-4
      is level on validation (0.761) and lower on the O, the dolphin and the 150x150 X (0.64).
      Consensus lowers validation coverage (0.755 at 0.2, 0.736 at 0.5) and the X (0.80 and
      0.78), though one seed at 0.2 covered 0.88 of the X and 0.90 of the O: its other two
      seeds covered 0.82 and 0.70. None lifts `mapf_dqn` above the greedy bot (0.86 and 0.91)
      on the X and the O, and none is chosen by validation, so the preset is unchanged. The
      probes' train times are those of two or three jobs sharing the two cores, not a timing.
    algos: [mapf_dqn]
    fields: [coverage]
    tags: [val_own, x, o, house, dolphin, mandala, x150]
    settings: [algo.buffer.batch_size, algo.updates_per_batch, algo.target_update_interval,
               algo.lr, algo.consensus]

  - title: "Pattern formation: the comparison before the fix of the env's last reward, two tracks"
    folders: ["fair_none/learners/[0-2]", "fair_none/learners/[6-8]", fair_none/bots, fair_none_central, fair_none_ddqn, fair_search]
    tracks: assist
    text: >-
      The previous section's comparison with runs made before the fix of the env's last
      reward, which stored every episode's last reward as 0 in training (results/README.md;
      the bots' rows do not depend on it, and evaluations never lost a reward). The same
      preset and evaluations, but on the `search` track `centralized` has the rate 5e-4 of the
      first search and `ddqn` its target every 200 steps. On the headline track the learners'
      coverage before and after the fix lies mostly within the spread of seeds: `mapf_dqn`
      0.76 ± 0.02 of unseen training-size patterns, 0.84 / 0.87 / 0.71 / 0.78 / 0.51 of the
      five 40x40 shapes and 0.70 of the 150x150 X (after it 0.76 ± 0.01, 0.83 / 0.88 / 0.70 /
      0.77 / 0.49 and 0.71); the largest change is `maddpg` on the 150x150 X (0.46 ± 0.10
      before, 0.36 ± 0.03 after).
    algos: [mapf_dqn, ddqn, centralized, maddpg, greedy, random]
    fields: [coverage, success_rate, return]
    tags: [x16, o16, house16, dolphin16, mandala16, x150]
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.max_steps,
               env.idle_reward, algo.n_step, train.total_frames]

  - title: "Pattern formation: the zero-shot shapes with 2 episodes per run, before the fix, two tracks"
    folders: [fair_none, fair_search]
    tracks: assist
    text: >-
      The runs of `results/fair_none` and `results/fair_search`, made before the fix of the
      env's last reward, on the five 40x40 shapes with the 2 episodes each that training
      played at its end (the quick preset now plays 16), where the previous section replays
      the same final weights on the same evaluation seeds with 16 (`phalanx evaluate <run>
      env.height=40 env.width=40 env.shape=<shape> env.n_agents=null env.n_landmarks=null
      env.max_steps=200 episodes=16 tag=<shape>16`). Its `centralized` rows include the runs
      with the rate 5e-4 of the first search and its `ddqn` rows are the runs with a target
      every 200 steps. A learner's 2-episode coverage of a shape differs from its 16-episode
      one by 0.02 on average and up to 0.11 on the headline track (0.01 and 0.03 with the
      `search` assist), enough to reorder methods a few points apart: with 2 `mapf_dqn`
      seemed above the greedy bot on the X (0.85 against 0.83), with 16 it is below it (0.84
      against 0.86).
    algos: [mapf_dqn, ddqn, centralized, maddpg, greedy, random]
    fields: [coverage]
    tags: [x, o, house, dolphin, mandala]
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.max_steps,
               env.idle_reward, algo.n_step, train.total_frames]

  - title: "Pattern formation: what the agents do while they see no landmark, no assist"
    folders: [fair_none_after_fix, fair_none/bots]
    text: >-
      The first table's headline runs, replayed on their final evaluation's 32 episodes
      (`phalanx evaluate <run> episodes=32 tag=behaviour`, the same coverage): of the steps
      of agents not yet committed, the share with no free landmark in view (`blind_share`);
      of those blind steps, the share in which the agent stayed put (`blind_stay`) and the
      share in which it repeated its last move (`blind_straight`); of all chosen moves, the
      share that failed (`blocked_moves`: a wall, an agent, a lost contest). Agents are blind
      in most of their searching steps. The greedy bot walks straight on and turns when
      blocked. With the idle term of the quick preset the learners seldom stay put
      (`mapf_dqn` in an eighth of its blind steps, the others in a thirty-fifth or less) and
      2-7% of their moves fail, but they repeat their last move in 38-60% of their blind steps
      (per run) against the bot's 86%: they search less straight than the bot. The same
      learners with the one-step preset and no idle term (`results/onestep_none`, before the
      fix of the env's last reward) stayed put in up to 28% of their blind steps and 16-26%
      of their moves failed.
    algos: [mapf_dqn, ddqn, centralized, maddpg, greedy, random]
    fields: [coverage]
    tags: [behaviour]
    tag_fields: [blind_share, blind_stay, blind_straight, blocked_moves]
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.max_steps]

  - title: "Pattern formation: the last networks or the best on validation, no assist"
    folders: [fair_none_after_fix, select_none]
    text: >-
      The first table's headline learners judged by other networks: the same commands with
      `eval.select=best` (results/select_none), which keeps the networks of the periodic
      evaluation (every 8,000 frames, 8 episodes) that covered the most of the validation
      patterns, unseen random patterns of the training distribution whose seeds no test
      uses, and judges the run by them; battle's preset does so. Training is the same
      (same seeds; every `train/` column of `metrics.csv` equals the first table's run's),
      so the rows differ only in which networks are evaluated. The selection helps no
      method consistently, so the formation preset keeps the last networks: `centralized`
      gains on every shape (0.02-0.07, the 150x150 X 0.57 to 0.64), `maddpg` loses on every
      one (the house 0.645 to 0.597, the dolphin 0.66 to 0.61), and `mapf_dqn` and `ddqn`
      move by -0.02 to +0.03 either way (`mapf_dqn` on the X 0.83 to 0.85, still below the
      greedy bot's 0.86, on the O 0.88 to 0.87). The selected evaluations came at 64,000
      to 96,000 of the 100,000 frames; from 48,000 frames on, a periodic evaluation's
      coverage moves by 0.03 on average from the one before (median 0.02), as much as the
      learners' differences, and a network's rank on 24x24 validation patterns does not
      carry over to the 40x40 shapes (`maddpg` seed 1: selected at 0.712 on validation, then 0.63 on the
      house, its last networks 0.73). The train times are of different days, each with two
      jobs on the two cores.
    algos: [mapf_dqn, ddqn, centralized, maddpg]
    against: eval.select
    fields: [coverage]
    tags: [x16, o16, house16, dolphin16, mandala16, x150]
    settings: [env.height, env.width, env.n_landmarks, env.max_steps, eval.every,
               eval.episodes, train.total_frames]

  - title: "Pattern formation: the centralized network's two inputs, no assist"
    folders: [fair_none_joint, "onestep_none/learners/[345]"]
    text: >-
      `centralized` on the headline track of the one-step preset (no n-step returns, no idle
      term) with the thesis's joint input
      (`algo.network=joint`: the 30 agents' views stacked as channels, not aligned with each
      other) and with the quick preset's pooled input (each agent's own view encoded, then
      pooled over the team). The joint rows ran with the network's defaults before the search
      (the note under the commands lists what the same command gives today). The first
      table's pooled runs with today's preset (rate 1e-4, after the fix of the env's last
      reward) cover 0.76 ± 0.01 of unseen training-size patterns.
    fields: [coverage]
    tags: [x, o, house, dolphin, mandala, x150]
    settings: [env.height, env.width, env.n_landmarks, env.max_steps, train.total_frames]

  - title: "Pattern formation: equal tuning, no assist"
    folders: [tune_none]
    text: >-
      `bench/tune.py` on the headline track (`assist=none`): every learner the same search of
      2 x 2 candidates (`bench/tuning.yaml`: the learning rate and the target's pace; for
      `maddpg` the actors' rate and the soft target's step), 3 seeds each, the formation quick
      preset's budget, scored on validation episodes (unseen random patterns of the training
      distribution with evaluation seeds of their own, `seed + 20000`), never on the test
      shapes, which these runs do not play. The coverage column is that validation score; the
      search selects each learner's best mean (`python bench/tune.py --algos mapf_dqn maddpg
      ddqn --set env=formation experiment=quick assist=none threads=1`; its output per learner
      in `results/tune_none/bench_tune_<algo>.json`): for `mapf_dqn` the four candidates lie
      within 0.016 of each other, for `maddpg` the faster actor and target win by 0.08 over
      the next, for `ddqn` (one network shared by the team, MAPF-DQN's other values) the
      faster rate with the frequent target wins, 0.75 ± 0.02, by 0.02 over `mapf_dqn`'s
      values. `centralized` was searched as the pooled network with the per-agent nets' MLP
      encoder (`--set ... algo.network=pooled algo.trunk=mlp`: five times faster than its CNN
      encoder, 1.9 s against 9.3 s per quick iteration; the joint network has not been
      searched): the faster rate with the frequent target wins, 0.69 ± 0.02, by 0.025 over
      the next. The quick preset holds the selected values, each with its reason.
    algos: [mapf_dqn, ddqn, centralized, maddpg]
    fields: [coverage]
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.max_steps,
               env.team_reward, env.approach_reward, train.total_frames, eval.seed_offset]

  - title: "Pattern formation: equal tuning under today's preset, no assist"
    folders: [tune_preset]
    text: >-
      The previous table's search again, with the formation quick preset as it is today
      (5-step returns and the idle cost for every learner, which entered the preset after
      that search, chosen on MAPF-DQN's validation runs alone): `python bench/tune.py --algos
      <algo> --out <dir> --set env=formation experiment=quick assist=none threads=1`, the
      same 2 x 2 candidates, seeds and validation episodes (its output per learner in
      `results/tune_preset/bench_tune_<algo>.json`). `mapf_dqn` keeps its values (rate 1e-4,
      target every 200 steps, 0.764 ± 0.008; the four candidates within 0.01) and `maddpg`
      its own (actors' rate 1e-3, soft target 0.02, 0.710 ± 0.046; the next 0.683).
      `centralized` moves to the rate 1e-4 (0.742 ± 0.039 against the earlier 5e-4's 0.741:
      its four candidates lie within 0.02), which the quick preset now holds; the first
      table's `centralized` rows are runs with it. `ddqn` picks a target every 1,000 steps at
      its rate of 5e-4 (0.799 ± 0.042 against the preset's 0.759 ± 0.023, the widest gap of
      the four searches, most of it from one seed: 0.794 / 0.759 / 0.843 against 0.784 /
      0.755 / 0.739), which the quick preset now holds; the first table's `ddqn` rows are runs
      with it. The train times depend on how many runs shared the
      two cores (two to six).
    algos: [mapf_dqn, ddqn, centralized, maddpg]
    fields: [coverage]
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.max_steps,
               env.team_reward, env.approach_reward, env.idle_reward, algo.n_step,
               train.total_frames, eval.seed_offset]

  - title: "Pattern formation: MAPF-DQN's searching agents, validation probes, no assist"
    folders: ["tune_none/mapf_dqn/lr=0.0001,target_update_interval=200_s*", probe_none]
    text: >-
      What helps MAPF-DQN's agents while they see no landmark (previous section), measured as
      the equal search measures, on validation episodes (unseen random patterns of the
      training distribution, evaluation seeds `seed + 20000`; no test shape played), at the
      quick preset's frame budget and replay ratio, no assist. The first row is the quick
      preset as it was searched, with one-step targets and no idle term (its runs are the
      search's selected candidate). `algo.n_step=5` sums five steps of reward before the
      bootstrap; `env.idle_reward=-0.1` charges a searching agent every step it ends where it
      started without committing (it stayed off a landmark, or its move failed);
      `algo.gamma` the discount. Rows with one run are probes of one seed. Both options
      together are the quick preset now, for every formation method alike (the first
      section's runs).
    algos: [mapf_dqn]
    fields: [coverage, blind_stay, blind_straight, blocked_moves]
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.max_steps,
               env.team_reward, env.approach_reward, train.total_frames, eval.seed_offset]

  - title: "Pattern formation: learned memory under the quick preset, no assist"
    folders: ["fair_none/learners/[0-2]", memory_none, gru_none]
    text: >-
      The `mapf_dqn` runs of the comparison before the fix of the env's last reward
      (feed-forward networks over two-frame views) next to the
      same learner with a memory of the episode that no rule acts on, trained with today's
      quick preset (5-step returns, the idle term, a target every 200 steps), seeds 0-2, the
      40x40 shapes with 16 episodes per run: `env.memory=true`, the two memory planes of the
      next section (where the agent has never looked, where it last saw a free landmark of its
      team); `algo.recurrent=true`, each agent's network with a GRU of 128 units whose state
      lasts the episode over single-frame views, replayed as sequences of 10 steps (the first
      2 only warm it, 4 sequences per agent and update) whose 5-step windows stop at the
      sequence's end. Neither helps. Both are level with the feed-forward net on the training
      distribution (0.76); the planes cover 0.05 more of the mandala, less of the X (0.80
      against 0.84), the O and the dolphin; the GRU less of every shape but the mandala, the
      dolphin by 0.09; and both far less of the 150x150 X (0.47 and 0.52 against 0.70). With
      the planes blind agents stay put more (17% of blind steps on the X against 10%) and go
      straight less (44% against 54%), the GRU's even less (35%; the `blind_*` fields of
      `eval_x16.json`). Under the earlier one-step preset the GRU covered 0.67 of the training
      distribution (next section); its train time, like the planes', is that of five jobs
      sharing the two cores.
    algos: [mapf_dqn]
    fields: [coverage, success_rate, return]
    tags: [x16, o16, house16, dolphin16, mandala16, x150]
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.max_steps,
               env.idle_reward, algo.n_step, train.total_frames]

  - title: "Pattern formation: learned memory for MAPF-DQN, no assist"
    folders: [fair_none_memory, fair_none_gru]
    text: >-
      `mapf_dqn` with two-frame views and feed-forward networks next to two ways of letting
      the network itself remember the episode, with no rule choosing moves (`assist=none`), at
      the same frame budget and replay ratio, all three with a target every 500 steps (the
      preset's value when they were made): `env.memory=true` adds
      two coarse egocentric planes of what the agent has seen; `algo.recurrent=true` with
      `algo.sequence_length=10` gives each agent's network a GRU of 128 units whose state lasts
      the episode (single-frame views, `env.history=false`), replayed as sequences of 10 steps
      from the stored state, the first 2 only warming it, 4 sequences per agent and update (32
      trained agent transitions, as the feed-forward net's 32). Neither beats the feed-forward
      net at this budget; the GRU does worse on the 150x150 X.
    algos: [mapf_dqn]
    fields: [coverage, success_rate, return]
    tags: [x, o, house, dolphin, mandala, x150]
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.max_steps,
               env.team_reward, env.approach_reward, train.total_frames]

  - title: "Pattern formation: a curriculum up to the thesis's 150x150 scale, no assist"
    folders: [scale]
    text: >-
      `phalanx train experiment=scale` (one seed): MAPF-DQN trained on random patterns with
      one agent per landmark through three grids, 40x40 with 80 agents to 200,000 frames,
      80x80 with 200 to 300,000, 150x150 with 532 (the landmark count of the thesis's X) to
      340,000, the networks built for the first 80 agents (agent i of a larger team acts with
      network i mod 80), at the quick preset's replay ratio, no assist. 93 minutes on one core
      of this 2-core CPU beside other jobs. The coverage column is the final evaluation, on the
      150x150 X with 532 agents and 500 steps (2 episodes), as the x150 column; x, o, house,
      dolphin and mandala are the 40x40 shapes, 200 steps, 2 episodes each (`phalanx evaluate
      <run> env.height=40 env.width=40 env.shape=<shape> env.n_agents=null
      env.n_landmarks=null env.max_steps=200 episodes=2 tag=<shape>`). It does worse than the
      quick preset's MAPF-DQN of the time trained at 24x24 alone (0.75 / 0.82 / 0.69 / 0.71 /
      0.49 and 0.63 on the 150x150 X, where the greedy bot also covers 0.63): the training
      coverage on random patterns fell with each larger grid (last 20 iterations of each
      phase, epsilon 0.01: 0.67, 0.48, 0.39), and the last phase had 21 iterations. One seed:
      a measurement of this preset, not a comparison.
    algos: [mapf_dqn]
    fields: [coverage, return]
    tags: [x, o, house, dolphin, mandala, x150]
    settings: [env.height, env.width, env.n_landmarks, env.max_steps, env_schedule,
               train.total_frames]

  - title: "Pattern formation: zero-shot coverage of thin and thick shapes"
    folders: [main_job, main_job_explore, main_job_unreachable, main_job_up64, ddqn_search,
              ddqn_reachable, ddqn_reachable_60]
    text: >-
      `mapf_dqn` on formation and a parameter-shared Double DQN (`algo=ddqn`), with the quick
      preset's values when these runs were made (the note under the commands lists what
      differs today: the `ddqn` rows here had the DQN family's own learner, not `mapf_dqn`'s,
      and a tenth of its replay ratio), trained on random patterns and evaluated zero-shot on two thin
      spirals and two thick letters on a larger grid, one agent per landmark, by
      `bench/zero_shot.py` (command below the table). The rows differ in what an agent that
      sees no reachable free landmark does (the `assist`): `explore` takes
      the greedy bot's exploring move when no free landmark is in view, `explore_unreachable`
      also when no path inside the view reaches the landmarks it sees, and `search` instead
      walks the shortest path through its own memory of the episode to the nearest remembered
      free landmark or never-seen cell; and in the optimizer steps per iteration
      (`algo.updates_per_batch`). The bots play the same episodes; `greedy (search=True)` is
      the greedy bot with the `search` assist.
    algos: [mapf_dqn, ddqn, greedy, random]
    fields: [coverage]
    tags: [zs_spiral, zs_spiral2, zs_letter_f, zs_letter_e]
    bench: "*/bench_zero_shot*.json"
    yardsticks: main_job/bench_zero_shot_s?.json
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.approach_reward,
               algo.lr, algo.target_update_interval, train.total_frames]

  - title: "Battle: the quick preset against the bots"
    folders: [battle_mix7, battle_select_scripted, battle_select]
    text: >-
      Red `dueling_ddqn` teams trained with the battle quick preset: 320,000 frames of a
      curriculum (`opponent_schedule`: self-play, the scripted bot in half the sub-envs from
      80,000 frames, from 200,000 the scripted bot in 4 of the 8 sub-envs, the random bot in
      3 and self-play in 1), seeds 0-4, evaluated by `python bench/battle_table.py <runs>
      --opponents random scripted --episodes 50` (columns vs_random, vs_scripted) and with
      `--episodes 200 --suffix 200` (vs_random200, vs_scripted200). The three rows are the
      same training (the metrics' `train/` columns are equal row for row); they differ in
      which networks are judged. The last ones (`eval.select=last`): every seed beats the
      random bot, but the win rate against the scripted bot swings between evaluations late
      in training (seed 4: 1.00, 0.38, 0.50 at 272k, 304k, 320k frames) and seed 4 ends at
      0.54 over 200 episodes. `eval.select=best` keeps the networks of the best periodic
      evaluation, played on validation episodes (other seeds than the test's): chosen against
      the scripted bot alone (24 episodes), a seed's chosen networks lose a quarter of their
      games to the random bot (seed 2: 0.74); chosen against both bots, each in half of 32
      episodes (`eval.opponent=scripted+random`: the preset), every seed wins at least 0.99
      against the random bot and 0.82 against the scripted bot over 200 test episodes (the
      50-episode columns: 1.00 and 0.78-0.98). The last row's win rate and alive ratio are
      its final evaluation against both bots, the other rows' against the scripted bot. The
      first row's 200-episode columns were played by the same last networks of a re-training
      of each seed (its 50-episode columns reproduced exactly). Win rate is the share of
      episodes red wins (at the step limit, the side with more living agents wins); alive
      ratio is red's living agents over blue's at the episode end.
    algos: [dueling_ddqn]
    fields: [win_rate, alive_ratio]
    tags: [vs_random, vs_scripted, vs_random200, vs_scripted200]
    tag_fields: [win_rate]
    settings: [env.n_per_team, env.height, env.width, env.view_radius, env.max_steps,
               train.total_frames]

  - title: "Battle: the four DQN variants with the quick preset"
    folders: [battle_ddqn, battle_select, battle_variants]
    text: >-
      Chapter 3's learner, Double DQN with one network shared by the team (`ddqn`), trained
      with the battle quick preset exactly as the previous section's `dueling_ddqn` (the
      curriculum, 320,000 frames, the networks of the best validation evaluation against both
      bots, `eval.select=best`; the two runs' resolved configs differ in `algo.dueling`
      alone): `phalanx train env=battle experiment=quick algo=ddqn seed=S threads=1`, seeds
      0-4, evaluated by `python bench/battle_table.py <runs> --opponents random scripted
      --episodes 50` and `--episodes 200 --suffix 200`. Both win every test episode against
      the random bot on every seed; against the scripted bot over 200 episodes `ddqn` wins
      0.93 ± 0.06 (its seeds 0.85-0.995), `dueling_ddqn` 0.93 ± 0.06 (0.825-0.97): on this
      preset the dueling head changes nothing beyond the spread of seeds. Without the double
      target the same preset is far less reliable (`algo=dqn`, `algo=dueling_dqn`, seeds 0-4,
      `results/battle_variants`): over 200 episodes `dqn` wins 0.86 ± 0.32 against the random
      bot (seed 1 at 0.28, the others 0.995-1.00) and 0.70 ± 0.18 against the scripted one
      (seed 4 at 0.46), `dueling_dqn` 0.98 ± 0.03 against random (seed 1 at 0.94) and 0.76 ±
      0.31 against scripted (seed 2 at 0.24, the others 0.72-0.98): two of five `dqn` seeds
      and two of five `dueling_dqn` seeds miss 0.95 against random or 0.6 against scripted,
      none of the ten double-target runs does. The win rate and
      alive ratio columns are the final evaluation against both bots. The `ddqn` runs'
      train times are of two runs sharing the two cores (the three variants'), the
      `dueling_ddqn` runs' of up to four.
    algos: [ddqn, dueling_ddqn, dqn, dueling_dqn]
    fields: [win_rate, alive_ratio]
    tags: [vs_random, vs_scripted, vs_random200, vs_scripted200]
    tag_fields: [win_rate]
    settings: [env.n_per_team, env.height, env.width, env.view_radius, env.max_steps,
               train.total_frames, eval.select]

  - title: "Battle: the networks of the best evaluation against the worse bot"
    folders: [battle_variants, battle_variants_worst]
    text: >-
      The two single-target variants of the previous section (`dqn`, `dueling_dqn`, seeds
      0-4), trained again with `eval.select_by=worst`: the periodic validation evaluations
      against both bots are ranked by the lower of the two bots' win rates instead of the win
      rate over all their episodes (`pooled`, the preset). Training is the same: every
      `train/` column and every pooled evaluation of the ten `metrics.csv` equals that of
      `results/battle_variants`, so the two rows of a variant differ only in which networks
      are judged, and the new runs' `eval/win_rate_vs_scripted` and `eval/win_rate_vs_random`
      columns show what each evaluation of the earlier runs saw. Nine of the ten runs keep the
      same networks under both rules. The failing seeds fail at every late evaluation:
      `dqn` seed 1 beat the random bot in every validation episode until 208,000 frames,
      then in 25-100% of them (the random bot enters the curriculum at 200,000 frames), and
      `dqn` seed 4 won at most 0.375 of its episodes against the scripted bot from 144,000
      frames on. The one run whose choice changes, `dueling_dqn` seed 2, trades one bot for
      the other: over 200 test episodes 0.995 against random and 0.24 against scripted
      before, 0.445 and 0.475 after. Selection does not rescue these seeds; the double
      target does (the previous section), and the preset keeps `pooled`. Columns vs_random200
      and vs_scripted200 are 200 test episodes against each bot (`python bench/battle_table.py
      <runs> --opponents random scripted --episodes 200 --suffix 200 --reuse`); win rate and
      the per-bot columns are the final evaluation against both bots (16 episodes each). The
      `worst` runs' train times are of two runs sharing the two cores with the test suite.
    algos: [dqn, dueling_dqn]
    fields: [win_rate, win_rate_vs_scripted, win_rate_vs_random]
    tags: [vs_random200, vs_scripted200]
    tag_fields: [win_rate]
    settings: [env.n_per_team, env.height, env.width, env.view_radius, env.max_steps,
               train.total_frames, eval.select]

  - title: "Battle: when the random bot enters the curriculum"
    folders: [battle_320k, battle_320k_a, battle_320k_b]
    text: >-
      Red `dueling_ddqn` teams trained with the earlier battle quick preset: 320,000 frames of
      a curriculum (`opponent_schedule`: self-play, the scripted bot in half the sub-envs from
      80,000 frames, the scripted and the random bot in three quarters from 200,000), judged
      by their last networks and evaluated against `eval.opponent=scripted`, seeds 0-4,
      evaluated by `python bench/battle_table.py <runs> --opponents random scripted
      --episodes 50`; the rows differ only in when the random bot enters, the earlier
      preset's 200,000 in the middle. At 140,000 every seed beats the random bot, but the
      scripted bot falls to 0.40-0.78 per seed (0.68-0.90 from 200,000), so the preset keeps
      200,000; at 280,000 both fall. Win
      rate is the share of episodes red wins (at the step limit, the side with more living
      agents wins); alive ratio is red's living agents over blue's at the episode end. The
      seeds that fall short against the random bot play to the step limit (`steps` in
      `bench_battle_table.json`): they wait for an opponent that does not come.
    algos: [dueling_ddqn]
    fields: [win_rate, alive_ratio]
    tags: [vs_random, vs_scripted]
    tag_fields: [win_rate]
    settings: [env.n_per_team, env.height, env.width, env.view_radius, env.max_steps]

  - title: "Battle: n-step returns, probes of two seeds"
    folders: ["battle_320k/B_s[01]", battle_n3, battle_n5]
    against: algo.n_step
    text: >-
      The earlier quick preset's `dueling_ddqn` (one-step targets, judged by its last
      networks; the previous table's middle row, seeds 0 and 1) next to the same preset with
      3- and 5-step returns (`algo.n_step`, as the formation learners use), seeds 0 and 1
      only: seed 1 is the one that preset leaves waiting for the random bot. Evaluated like the previous table, 50 episodes per opponent.
      Both multi-step rows beat the random bot in every episode, seed 1 included, but lose to
      the scripted bot: 0.38 and 0.42 of its episodes won with 3 steps, 0.36 and 0.14 with 5,
      against one-step targets' 0.68 and 0.84. Multi-step returns cure the waiting and cost
      the close fight, so the preset keeps one-step targets; the 5-step sweep was stopped after
      these two seeds. The probes' train times are those of four to six jobs sharing the two
      cores.
    algos: [dueling_ddqn]
    fields: [win_rate, alive_ratio]
    tags: [vs_random, vs_scripted]
    settings: [env.n_per_team, env.height, env.width, env.view_radius, env.max_steps,
               train.total_frames]

  - title: "Battle: the random bot's phase with less self-play"
    folders: ["battle_320k/B_s*", battle_mix7, battle_mix1]
    against: opponent_schedule
    text: >-
      The earlier quick preset's `dueling_ddqn` (the second battle table's middle row) next to
      the same curriculum whose last phase, from 200,000 frames, has fewer self-play sub-envs
      than that preset's 2 of 8 (3 scripted, 3 random), all judged by their last networks: `opponent_mix: 0.875`, 4 scripted, 3 random and
      1 self-play, and `opponent_mix: 1.0`, 4 scripted and 4 random, so the team meets the
      scripted bot as often as in the phase before. Seeds 0-4, evaluated like the second
      table, 50 episodes per opponent. With either, every seed beats the random bot in every
      episode (0.75: 0.93 ± 0.16, one seed at 0.64), but one seed falls below 0.6
      against the scripted bot: 0.82, 0.84, 0.96, 0.74, 0.48 per seed with 0.875 (0.77 ±
      0.18), 0.80, 0.56, 0.78, 0.74, 0.74 with 1.0 (0.72 ± 0.10), 0.75 0.68-0.90 (0.80 ±
      0.10). None meets 0.95 against random and 0.6 against scripted on every seed by its
      last networks; the 0.875 curriculum does with the networks of its best validation
      (first battle table), today's preset. The probes' train times are those of three to five jobs sharing the two
      cores.
    algos: [dueling_ddqn]
    fields: [win_rate, alive_ratio]
    tags: [vs_random, vs_scripted]
    settings: [env.n_per_team, env.height, env.width, env.view_radius, env.max_steps,
               train.total_frames]

  - title: "Battle: the earlier 160,000-frame preset against the bots and a DQN team"
    folders: battle
    text: >-
      Red teams trained with the battle quick preset as it was before, 160,000 frames with the
      random bot from 140,000 (`opponent_schedule`:
      self-play, then the scripted bot in part of the sub-envs, then the scripted and the
      random bot), evaluated by `python bench/battle_table.py <runs> --opponents random
      scripted dqn`: against the random bot, the scripted bot, and the `dqn` run of the same
      seed (playing blue with its own blue team; for the `dqn` rows that is their own blue
      side). Win rate is the share of episodes red wins; alive ratio is red's living agents
      over blue's at the episode end.
    algos: [dueling_ddqn, dqn]
    fields: [win_rate, alive_ratio]
    tags: [vs_random, vs_scripted, vs_dqn]
    tag_fields: [win_rate]
    settings: [env.n_per_team, env.height, env.width, env.view_radius, env.max_steps,
               train.total_frames]

  - title: "Battle: the scripted bot in the curriculum from 40,000 frames"
    folders: battle_early
    text: >-
      The 160,000-frame table's `dueling_ddqn` with one change to the curriculum: the scripted
      bot enters the training mix at 40,000 frames instead of 80,000 (the random bot still at
      120,000 for a quarter of the sub-envs), so the team meets it for three quarters of its
      budget instead of half. Evaluated like the first table, 50 episodes per opponent. It
      does not make the seeds agree: compare the vs_scripted column with the 160,000-frame table's.
      The weak seeds play long episodes against the scripted bot (their `steps` in
      `bench_battle_table.json`): they do not close in.
    algos: [dueling_ddqn]
    fields: [win_rate, alive_ratio]
    tags: [vs_random, vs_scripted]
    tag_fields: [win_rate]
    settings: [env.n_per_team, env.height, env.width, env.view_radius, env.max_steps,
               train.total_frames]

  - title: "MAgent2's battle: against its random team"
    folders: magent2
    text: >-
      MAgent2's own `battle_v4` (map 20: 12 against 12, 21 actions, MAgent2's rewards, 300
      steps) through torchrl's PettingZoo wrapper, red trained by the quick preset's Double DQN
      against MAgent2's random team (`opponent=random`) or in self-play (`opponent=self`), and
      evaluated against the random team; `random` is the random team against itself. A win is
      more living agents than blue at the episode end (a team wiped out ends it).
    algos: [ddqn, random]
    fields: [win_rate, alive_ratio, return, steps]
    settings: [env.map_size, env.max_cycles, collector.frames_per_batch, algo.updates_per_batch,
               train.total_frames]

  - title: "Pattern formation: coverage against the view radius after the fix of the env's last reward, no assist"
    folders: [radius_none_after_fix, "fair_none_after_fix/m*", "fair_none_after_fix/c*",
              radius_none/bots, fair_none/bots]
    text: >-
      Figure 5.4 under the first section's protocol and preset (5-step returns, the idle
      term), after the fix of the env's last reward: the learned policies alone
      (`assist=none`) and the bots at each view radius `env.view_radius` (views of `2k+1`
      cells a side), trained on random patterns of 30 landmarks at 24x24 and evaluated on
      unseen ones; the radius-3 runs are the first section's, and every learner has today's
      tuned values at every radius (`centralized` the rate 1e-4). At radius 1 (3x3 views)
      `centralized` (0.61) and `maddpg` (0.60) cover more than `mapf_dqn` (0.54), the
      thesis's order at that radius; at radius 2 `centralized` leads (0.73, the other two
      0.68); at radius 3 `mapf_dqn` and `centralized` are level (0.76) with `maddpg` behind
      (0.72), and at radius 4 too (0.80 and 0.79, `maddpg` 0.71; the thesis has `mapf_dqn`
      and the centralized network level in success rate from radius 4, `maddpg` less
      stable). Every learner gains with the radius, `maddpg` not after radius 3; the greedy
      bot covers more than every learner at every radius (0.75 at radius 1, 0.83 at radius
      4). The values are within 0.05 of the same sweep before the fix (next section).
    against: env.view_radius
    algos: [mapf_dqn, centralized, maddpg, greedy, random]
    fields: [coverage, success_rate, return]
    tags: []
    settings: [env.height, env.width, env.n_landmarks, env.max_steps, env.team_reward,
               env.approach_reward, env.idle_reward, train.total_frames]

  - title: "Pattern formation: coverage against the view radius, no assist, before the fix"
    folders: [radius_none, "fair_none/learners/[0-8]", fair_none/bots]
    text: >-
      Figure 5.4 under the first section's protocol and preset (5-step returns, the idle
      term): the learned policies alone (`assist=none`) and the bots at each view radius
      `env.view_radius` (views of `2k+1` cells a side), trained on random patterns of 30
      landmarks at 24x24 and evaluated on unseen ones; the radius-3 runs are the first
      section's (`centralized` at every radius with the rate 5e-4 of the first search, its
      radius-3 runs the ones the comparison's tables replaced by the rate 1e-4; all made before
      the fix of the env's last reward). At radius 1 (3x3 views) `maddpg` and `centralized`
      cover more than `mapf_dqn`, the thesis's order at that radius, and they stay ahead at
      radius 2; from radius 3 `mapf_dqn` and `centralized` are level and `maddpg` behind,
      and at radius 4 `centralized` leads (the thesis has `mapf_dqn` and the centralized
      network level in success rate from radius 4, `maddpg` less stable). Every learner
      gains with the radius, `maddpg` least after radius 2; only `centralized` at radius 4
      comes within 0.01 of the greedy bot.
    against: env.view_radius
    algos: [mapf_dqn, centralized, maddpg, greedy, random]
    fields: [coverage, success_rate, return]
    tags: []
    settings: [env.height, env.width, env.n_landmarks, env.max_steps, env.team_reward,
               env.approach_reward, env.idle_reward, train.total_frames]

  - title: "Pattern formation: coverage against the view radius, no assist, one-step preset"
    folders: [k_none, "onestep_none/learners/[0-8]", onestep_none/bots]
    text: >-
      Figure 5.4 under the first section's protocol with the one-step preset (no n-step
      returns, no idle term): the learned policies alone (`assist=none`) and the bots, the
      formation quick preset at each view radius `env.view_radius` (views of `2k+1` cells a
      side), trained on random patterns of 30 landmarks at 24x24 and evaluated on unseen
      ones; the radius-3 runs are those of `results/onestep_none`. At radius 1 (3x3 views) `maddpg` covers the most and `mapf_dqn` the least
      of the three, the thesis's order at that radius; at radius 3 the order turns
      (`mapf_dqn` first). The learners at radii 2 and 4 have not been run under this preset.
    against: env.view_radius
    algos: [mapf_dqn, centralized, maddpg, greedy, random]
    fields: [coverage, success_rate, return]
    tags: []
    settings: [env.height, env.width, env.n_landmarks, env.max_steps, env.team_reward,
               env.approach_reward, train.total_frames]

  - title: "Pattern formation: several teams after the fix of the env's last reward, no assist"
    folders: [teams_none_after_fix, "fair_none_after_fix/m*", "fair_none_after_fix/c*",
              teams_none/bots, fair_none/bots]
    text: >-
      Figures 5.5-5.7 remade after the fix of the env's last reward, with one to five
      teams (docs/figures/ch5_teams.png and ch5_teams_returns.png): `phalanx train env=formation experiment=quick assist=none algo=<algo> seed=S
      env.n_teams=T threads=1 'eval.zero_shot=[]'` for `mapf_dqn`, `centralized` and
      `maddpg`, seeds 0-2, every learner with today's tuned values (`centralized` the rate
      1e-4); one team is the first section's runs, the bots those of the next section (they
      do not train, so the fix does not touch them). With two teams `maddpg`
      covers the most (0.71), `mapf_dqn` is level with the greedy bot (0.67 and 0.67), and
      `centralized` is below it (0.65 ± 0.07, seeds 0.57-0.70). Before the fix (next section)
      the same two-team runs covered 0.69 (`mapf_dqn`), 0.69 (`maddpg`) and 0.76
      (`centralized`, then with the rate 5e-4 of the first search, not today's 1e-4, so its
      drop is the fix and the rate together, not told apart here). Coverage falls from one
      team to two for every method, least for `maddpg` (0.72 to 0.71). With three teams
      `mapf_dqn` covers the most (0.66 ± 0.02), above the greedy bot (0.61), `maddpg` 0.63 ±
      0.05 and `centralized` 0.60 ± 0.05 (seeds 0.55-0.65), level with the bot (before the
      fix 0.67, 0.65 and 0.70). With four `mapf_dqn` still covers the most (0.62 ± 0.01),
      `centralized` 0.60 ± 0.04 and `maddpg` 0.57 ± 0.06 (seeds 0.51-0.61), all above the
      bot's 0.55 (before the fix 0.64, 0.66 and 0.57). With five `mapf_dqn` covers 0.62 ±
      0.01, as with four, `centralized` 0.56 ± 0.04, above the bot's 0.51, and `maddpg` 0.47 ±
      0.09 (seeds 0.37-0.53), below it (before the fix 0.61, 0.61 and 0.48). Coverage falls
      with the number of teams for every method, least for `mapf_dqn`, which from three teams
      on covers the most.
    against: env.n_teams
    algos: [mapf_dqn, centralized, maddpg, greedy, random]
    fields: [coverage, success_rate, return]
    tags: []
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.max_steps,
               env.approach_reward, env.idle_reward, train.total_frames]

  - title: "Pattern formation: several teams, no assist, before the fix"
    folders: [teams_none, "fair_none/learners/[0-8]", fair_none/bots]
    text: >-
      Figures 5.5-5.7 under the first section's protocol and preset (5-step returns, the
      idle term, no assist): the landmarks of each random pattern (30 at 24x24) are split
      between `env.n_teams` teams by position, one agent per landmark; each team learns its
      own policy (its own networks and memory), and an agent also sees the other teams'
      agents and free landmarks. All made before the fix of the env's last reward; one team
      is the comparison's runs of that time (`results/fair_none`, `centralized` at every team
      count with the rate 5e-4 of the first search). With one team the
      greedy bot (which goes for the nearest free landmark of its own team) covers the most;
      from 2 teams on the learners cover more than it, `centralized` the most at 2, 3 and 4
      teams (0.66 against `mapf_dqn`'s 0.64 at 4), `mapf_dqn` and `centralized` level at 5
      (0.61 against the bot's 0.51); `maddpg` stays above the bot to 4 teams (0.57 against
      0.55) and falls below it at 5 (0.48 against 0.51). Coverage falls with the number of
      teams for every method. The old preset's `mapf_dqn` covered 0.24 at 3 teams (the "older
      preset" section). The 4-team learners' train times are those of four to six jobs
      sharing the two cores.
    against: env.n_teams
    algos: [mapf_dqn, centralized, maddpg, greedy, random]
    fields: [coverage, success_rate, return]
    tags: []
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.max_steps,
               env.approach_reward, env.idle_reward, train.total_frames]

  - title: "Pattern formation: several teams, older preset"
    folders: teams
    text: >-
      The landmarks of each random pattern are split between `env.n_teams` teams by position,
      with one agent per landmark; each team learns its own policy, and an agent also sees the
      other teams' agents and free landmarks. These runs use an older preset than the first
      section's: no approach term (`env.approach_reward=0`), `mapf_dqn` with a learning rate
      of 1e-3 and a target every 200 steps, no assist (see the commands). `centralized` and
      `maddpg` have not been run in this setting with their current networks and settings.
    against: env.n_teams
    algos: [mapf_dqn, greedy, random]
    fields: [coverage, success_rate, return]
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.max_steps,
               env.approach_reward, train.total_frames]

  - title: "Pattern formation: several teams with a wide view, older preset"
    folders: k6
    text: >-
      The several-teams setting for `mapf_dqn` and the bots, with a wider view
      (`env.view_radius` in the settings below), in the same older preset as the previous
      section.
    against: env.n_teams
    algos: [mapf_dqn, greedy, random]
    fields: [coverage, success_rate, return]
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.max_steps,
               env.approach_reward, train.total_frames]

  - title: "MADDPG: what makes it learn"
    folders: [maddpg_diagnosis]
    text: >-
      One seed (0) of `maddpg` on the formation quick preset of the time (20 optimizer steps
      of 128 team transitions per batch), without the zero-shot shapes, changing one thing at
      a time from its first setting (per-agent actors, a joint critic over the stacked views,
      every teammate's value in each actor's objective: it covered 0.04 at seed 0, below
      `random`'s 0.34; the runs are archived in `results/ch5`): the pooled critic with each
      actor maximizing its own value (`algo.actor_objective=own`) and a critic warm-up, then
      one shared actor, with each objective. A diagnosis on one seed, not a comparison.
    algos: [maddpg]
    fields: [coverage, return]


  - title: "Sanity: every learner on a tiny formation"
    folders: ["sanity/runs", "sanity/maddpg_heads"]
    against: algo.critic
    text: >-
      `python bench/sanity.py --out <dir>`: the tiny formation of `experiment=sanity` (6x6, 2
      agents, 2 landmarks, 20 steps, 48,000 frames), every learner and the bots on seeds 0-2
      (docs/baselines.md). The coverage column is the final evaluation of the networks of
      each run's best periodic evaluation on validation episodes (`eval.select=best`, 64
      episodes); `last` replays the last networks on the same episodes (`phalanx evaluate
      <run> eval.select=last episodes=64 tag=last`). A learner passes when its mean is at
      least random + 0.3 and within 0.1 of the greedy bot; a check that each learns, not a
      comparison (the replay ratios differ, below). Every learner passes with its best
      networks, and with its last networks every one but `maddpg` with the pooled critic
      (0.79 against the mark 0.80), whose periodic evaluations swing between 0.6 and 0.9 late
      in training; with the critic that has one output per own action
      (`algo.critic=pooled_heads`, `sanity/maddpg_heads`) it learns sooner and holds (0.92
      best, 0.92 last). These runs are made after the fix of the env's last reward (the
      runs in `sanity/before_fix` lost it; results/README.md).
    algos: [dueling_ddqn, mapf_dqn, dueling_dqn, ddqn, dqn, centralized, ctdt, maddpg, greedy, random]
    fields: [coverage]
    tags: [last]
    settings: [env.height, env.width, env.n_landmarks, env.view_radius, env.max_steps,
               env.team_reward, env.approach_reward, train.total_frames, eval.select]

  - title: "MADDPG: the per-action critic on the formation quick preset, no assist"
    folders: [maddpg_critic_probe, "fair_none/learners/[6-8]"]
    against: algo.critic
    text: >-
      A probe, not a tuned comparison: `maddpg` with the critic that has one output per own
      action (`algo.critic=pooled_heads`), which learns sooner and holds on the sanity task,
      trained with the formation quick preset and its headline evaluations (`phalanx train
      env=formation experiment=quick assist=none algo=maddpg algo.critic=pooled_heads
      seed=S`), next to the headline's pooled-critic runs. The per-action runs and one pooled
      run (seed 0) were made after the fix of the env's last reward, the headline's three
      before it (results/README.md). At this scale the per-action critic changes nothing
      beyond the spread of seeds (0.73 ± 0.04 of unseen training-size patterns against
      0.71 ± 0.07 for the four pooled runs; house 0.62 against 0.60), so the quick preset
      keeps the pooled critic, which the equal search tuned; the pooled run after the fix
      covers 0.67 at seed 0 (0.63 before it). The per-action runs' train time is that of
      runs that shared the two cores with two to three other processes.
    fields: [coverage]
    tags: [x16, o16, house16, dolphin16, mandala16, x150]
    settings: [env.height, env.width, env.n_landmarks, env.max_steps, train.total_frames]
