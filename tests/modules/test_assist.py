"""Assists: hand-written rules wrapping any group's policy (``assist=...``), the view memory
that ``search`` plans through, and that every algorithm runs with every assist."""

from __future__ import annotations

import pytest
import torch
from phalanx.envs.battle import BattleEnv
from phalanx.envs.formation import FormationEnv
from phalanx.modules.assist import ASSISTS, EmptyViewExplorer, make_assist

from phalanx.algorithms import ALGOS

STAY, UP, DOWN, LEFT, RIGHT = range(5)


def test_an_assist_needs_a_formation_env_and_a_known_kind():
    env = BattleEnv(num_envs=1, height=8, width=8, n_per_team=2, view_radius=1, max_steps=5)
    policy = ALGOS["random"]().build(env=env, group="red").policy(explore=False)
    assert make_assist(policy, kind="none", env=env, group="red") is policy
    with pytest.raises(ValueError, match="assist=explore needs a formation env"):
        make_assist(policy, kind="explore", env=env, group="red")
    with pytest.raises(ValueError, match="assist must be one of.*'sometimes'"):
        make_assist(policy, kind="sometimes", env=env, group="red")


LEARNING = [name for name in sorted(ALGOS) if name not in ("scripted",)]


@pytest.mark.parametrize("assist", ASSISTS)
@pytest.mark.parametrize("algo_name", LEARNING)
def test_every_formation_algorithm_acts_and_trains_with_every_assist(algo_name, assist):
    env = FormationEnv(num_envs=2, height=8, width=8, n_landmarks=3, view_radius=1, max_steps=6)
    algo = ALGOS[algo_name]()
    if hasattr(algo, "hidden_sizes"):
        algo.hidden_sizes = [8]
    learner = algo.build(env=env, group="team0")
    policy = make_assist(learner.policy(explore=True), kind=assist, env=env, group="team0")
    assert isinstance(policy, EmptyViewExplorer) == (assist != "none")
    rollout = env.rollout(6, policy, break_when_any_done=False)
    assert rollout["team0", "action"].shape == (2, 6, 3)
    learner.extend(rollout)
    learner.update(frames_seen=12)
    learner.load_state_dict(learner.state_dict())


def _memory(height=7, width=7, radius=1):
    """A ViewMemory planner and the memory of one agent that has seen the whole grid, open
    everywhere."""
    from phalanx.modules.assist import SEEN, ViewMemory

    planner = ViewMemory(view_radius=radius)
    rows, cols = planner.padded(height, width)
    memory = torch.full((1, rows, cols), SEEN, dtype=torch.uint8)  # the padding never counts
    return planner, memory, radius


def _plan(planner, memory, at, open_step=(True, True, True, True)) -> int:
    return planner.steps(memory, torch.tensor([at]), torch.tensor([open_step])).item()


def test_memory_walks_round_a_remembered_wall_to_a_remembered_landmark():
    from phalanx.modules.assist import BLOCKED, LANDMARK

    planner, memory, k = _memory()
    memory[0, 1 + k, 5 + k] |= LANDMARK  # a free landmark at (1, 5)
    assert _plan(planner, memory, (1, 1)) == RIGHT  # straight there while the way is open
    memory[0, k : k + 6, 3 + k] |= BLOCKED  # a wall down column 3, open only at row 6
    assert _plan(planner, memory, (1, 1)) == DOWN  # the short way round: down, across, up
    memory[0, 6 + k, 3 + k] |= BLOCKED  # the gap closed too: nothing reachable
    assert _plan(planner, memory, (1, 1)) == STAY


def test_memory_heads_for_the_nearest_never_seen_cell():
    from phalanx.modules.assist import LANDMARK

    planner, memory, k = _memory()
    memory[0, 6 + k, 0 + k] = 0  # (6, 0) never seen; everything else seen, empty
    assert _plan(planner, memory, (3, 0)) == DOWN
    # a never-seen cell nearer than a remembered landmark wins
    memory[0, 0 + k, 0 + k] |= LANDMARK
    assert _plan(planner, memory, (5, 0)) == DOWN
    assert _plan(planner, memory, (1, 0)) == UP
    # a move blocked right now is not taken: no other one gets closer, so none is planned (the
    # explorer then takes its exploring move; in play the blocker is in memory, planned round)
    assert _plan(planner, memory, (1, 0), open_step=(False, True, True, True)) == STAY


def test_memory_writes_views_at_positions_and_forgets_at_episode_start():
    from phalanx.modules.assist import BLOCKED, LANDMARK, SEEN, ViewMemory

    planner = ViewMemory(view_radius=1)
    walls = torch.zeros(2, 9, dtype=torch.bool)
    agents, landmarks = walls.clone(), walls.clone()
    landmarks[0, 2] = True  # agent 0 sees a landmark up and to the right of it
    agents[1, 7] = True  # agent 1 sees another agent below it
    positions = torch.tensor([[2, 2], [4, 4]])
    empty = torch.zeros(2, *planner.padded(6, 6), dtype=torch.uint8)
    both = torch.tensor([True, True])
    memory = planner.update(empty, both, positions, walls, agents, landmarks)
    assert not empty.any()  # the input is left as it is
    seen, blocked, marks = ((memory & bit).ne(0) for bit in (SEEN, BLOCKED, LANDMARK))
    # padded coordinates: cell (r, c) is [r + 1, c + 1]; a view covers [r, r + 2] x [c, c + 2]
    assert seen[0, 2:5, 2:5].all() and seen[0].sum() == 9
    assert marks[0].nonzero().tolist() == [[2, 4]]  # cell (1, 3)
    assert blocked[1].nonzero().tolist() == [[6, 5]]  # cell (5, 4)
    at = torch.tensor([[0, 0], [4, 4]])
    memory = planner.update(memory, torch.tensor([True, False]), at, walls, agents, walls)
    seen, blocked, marks = ((memory & bit).ne(0) for bit in (SEEN, BLOCKED, LANDMARK))
    assert seen[0].sum() == 9 and seen[0, 0:3, 0:3].all()  # agent 0 forgot its old view
    assert blocked[1].any() and not marks[1].any()  # agent 1 kept its memory


def test_search_memory_travels_in_the_tensordict_and_restarts_with_each_episode():
    """The memory is ``(group, "assist_memory")``: written to ``next``, carried by the env's
    step, zeroed where ``is_init`` (a collector adds InitTracker and the primer itself)."""
    from phalanx.collectors import make_collector
    from phalanx.modules.assist import MEMORY_KEY, SEEN

    from phalanx.algorithms import ALGOS

    env = FormationEnv(num_envs=2, height=8, width=8, n_landmarks=3, view_radius=1, max_steps=5)
    bot = ALGOS["random"]().build(env=env, group="team0")
    policy = make_assist(bot.policy(explore=False), kind="search", env=env, group="team0")
    collector = make_collector(env=env, policy=policy, frames_per_batch=16, total_frames=32)
    batches = [batch.clone() for batch in collector]
    collector.shutdown()
    batch = torch.cat(batches, 1)  # [2 envs, 16 steps]: episodes of 5 steps
    memory, following = batch["team0", MEMORY_KEY], batch["next", "team0", MEMORY_KEY]
    assert memory.shape == (2, 16, 3, 10, 10) and memory.dtype == torch.uint8
    starts = batch["is_init"].squeeze(-1)
    assert torch.equal(starts, batch["episode_step"].eq(0))
    assert not memory[starts].any()  # nothing remembered at an episode's first step
    seen = lambda m: (m & SEEN).ne(0).sum((-1, -2))  # noqa: E731
    # within an episode the seen cells only grow, and each step's memory is the last one's next
    within = ~starts[:, 1:]
    assert torch.equal(memory[:, 1:][within], following[:, :-1][within])
    assert (seen(following) >= seen(memory)).all() and (seen(following) >= 9).all()


def test_search_memory_follows_the_grid_of_each_env_and_serves_the_greedy_bot():
    from phalanx.algorithms import ALGOS
    from phalanx.evaluation import run_episodes

    env = FormationEnv(num_envs=2, height=10, width=10, n_landmarks=4, view_radius=1, max_steps=8)
    algo = ALGOS["ddqn"]()
    algo.hidden_sizes = [8]
    learned = algo.build(env=env, group="team0").policy(explore=True)
    policy = make_assist(learned, kind="search", env=env, group="team0")
    assert "grid_width" in policy.in_keys and "is_init" in policy.in_keys
    rollout = env.rollout(8, policy, break_when_any_done=False)
    assert rollout["next", "team0", "assist_memory"].shape == (2, 8, 4, 12, 12)  # padded 10x10
    # a policy for a larger grid (evaluation envs may differ from the training env): without
    # a carried memory the planner sizes one from the grid it is given
    bigger = FormationEnv(num_envs=1, height=12, width=9, n_landmarks=4, view_radius=1, max_steps=3)
    rollout = bigger.rollout(3, policy)
    assert rollout["next", "team0", "assist_memory"].shape == (1, 3, 4, 14, 11)
    bot = ALGOS["greedy"](reachable_only=True).build(env=env, group="team0")
    greedy = make_assist(bot.policy(explore=False), kind="search", env=env, group="team0")
    assert isinstance(greedy, EmptyViewExplorer) and greedy.rules.reachable_only
    fields, _ = run_episodes(env, greedy, 2)
    assert 0.0 <= fields["coverage"] <= 1.0 and fields["episodes"] == 2.0
    # the bot's generator is its learner's: seeded evaluations restart it
    from phalanx.evaluation import seeded_evaluation

    learner = bot
    cpu, draws = torch.device("cpu"), []
    for _ in range(2):
        with seeded_evaluation({"team0": learner}, 7, cpu):
            draws.append(torch.rand(1, generator=learner.module._generator(cpu)).item())
    assert draws[0] == draws[1] and learner.state_dict()["generators"]


def test_search_needs_the_grid_size_of_a_formation_env():
    class _NoGrid:
        observation_spec = {"coverage": None, "episode_step": None}
        view_radius = 2

    with pytest.raises(ValueError, match="_NoGrid writes no root 'grid_height'"):
        make_assist(None, kind="search", env=_NoGrid(), group="team0")
