"""The greedy formation bot: each decision rule on crafted views, and better than random."""

from __future__ import annotations

import pytest
import torch
from phalanx.envs.formation import FormationEnv
from phalanx.modules.greedy import EmptyViewExplorer, GreedyFormationPolicy, reachable_in_view
from tensordict import TensorDict
from tensordict.nn import TensorDictModuleBase

STAY, UP, DOWN, LEFT, RIGHT = range(5)
RADIUS, SIDE = 2, 5


def view(landmarks=(), walls=(), agents=(), n_channels=3) -> torch.Tensor:
    """One ``[C, 5, 5]`` view; cells are (row, col) offsets from the centre agent."""
    obs = torch.zeros(n_channels, SIDE, SIDE, dtype=torch.uint8)
    obs[1, RADIUS, RADIUS] = 1
    for channel, offsets in ((2, landmarks), (0, walls), (1, agents)):
        for d_row, d_col in offsets:
            obs[channel, RADIUS + d_row, RADIUS + d_col] = 1
    return obs


def decide(views, last_actions=None, group="team0", n_teams=1) -> list[int]:
    obs = torch.stack(views).unsqueeze(0)
    entries = {"observation": obs}
    if last_actions is not None:
        features = torch.zeros(1, len(views), 9)
        features[0, torch.arange(len(views)), torch.tensor(last_actions)] = 1
        entries["features"] = features
    td = TensorDict({group: TensorDict(entries, batch_size=(1, len(views)))}, batch_size=(1,))
    policy = GreedyFormationPolicy(group=group, view_radius=RADIUS, n_teams=n_teams, seed=0)
    return policy(td)[group, "action"][0].tolist()


def test_stays_on_a_free_landmark_to_commit():
    assert decide([view(landmarks=[(0, 0), (1, 0)])]) == [STAY]


def test_steps_toward_the_nearest_landmark_longer_axis_first():
    actions = decide(
        [
            view(landmarks=[(-2, -1), (2, 2)]),
            view(landmarks=[(1, 2)]),
            view(landmarks=[(0, -1)]),
            view(landmarks=[(2, 0)]),
        ]
    )
    assert actions == [UP, RIGHT, LEFT, DOWN]


def test_blocked_first_step_takes_the_other_axis():
    actions = decide(
        [view(landmarks=[(-2, 1)], walls=[(-1, 0)]), view(landmarks=[(1, -2)], agents=[(0, -1)])]
    )
    assert actions == [RIGHT, DOWN]


def test_ignores_landmarks_taken_by_agents_and_other_teams_agents():
    own_taken = view(landmarks=[(0, 1), (0, -2)], agents=[(0, 1)])
    other = view(landmarks=[(1, 0), (-2, 0)], n_channels=5)
    other[3, RADIUS + 1, RADIUS] = 1  # the other team's agent stands on the near landmark
    assert decide([own_taken]) == [LEFT]
    assert decide([other], group="blue", n_teams=2) == [UP]


def test_explores_along_its_last_move_and_turns_at_walls():
    open_view, walled = view(), view(walls=[(0, 1), (-1, 0)])
    actions = decide([open_view, open_view, walled], last_actions=[LEFT, DOWN, RIGHT])
    assert actions[:2] == [LEFT, DOWN]
    assert actions[2] in (DOWN, LEFT)


def test_bad_observation_shape_names_it():
    td = TensorDict(
        {"team0": TensorDict({"observation": torch.zeros(1, 2, 3, 7, 7)}, batch_size=(1, 2))},
        batch_size=(1,),
    )
    with pytest.raises(ValueError, match="7, 7"):
        GreedyFormationPolicy(group="team0", view_radius=RADIUS)(td)


def mean_coverage(policy: str, seed: int, n_teams: int = 1, history: bool = False) -> float:
    env = FormationEnv(
        num_envs=4, height=16, width=16, n_landmarks=12, n_teams=n_teams, view_radius=3,
        max_steps=60, history=history, seed=seed,
    )  # fmt: skip
    bots = [GreedyFormationPolicy.from_env(env, group, seed=seed) for group in env.groups]
    torch.manual_seed(seed)
    td = env.reset()
    for _ in range(env.max_steps):
        td = env.rand_action(td)
        if policy == "greedy":
            for bot in bots:
                td = bot(td)
        td = env.step(td)["next"]
        if td["done"].all():
            break
    return td["coverage"].mean().item()


@pytest.mark.parametrize(("n_teams", "history"), [(1, False), (2, True)])
def test_greedy_beats_random(n_teams, history):
    seeds = range(3)
    greedy = sum(mean_coverage("greedy", seed, n_teams, history) for seed in seeds) / 3
    random = sum(mean_coverage("random", seed, n_teams, history) for seed in seeds) / 3
    assert greedy > random + 0.25, (greedy, random)


class _Constant(TensorDictModuleBase):
    """Writes ``value`` as every agent's action of ``team0`` (a stand-in for a learned policy)."""

    def __init__(self, value: int) -> None:
        super().__init__()
        self.value = value
        self.in_keys, self.out_keys = [("team0", "observation")], [("team0", "action")]

    def forward(self, tensordict):
        batch, n = tensordict.get(("team0", "observation")).shape[:2]
        tensordict.set(("team0", "action"), torch.full((batch, n), self.value))
        return tensordict


def test_empty_view_explorer_overrides_only_agents_with_nothing_in_view():
    views = [view(landmarks=[(2, 2)]), view(), view(landmarks=[(0, 0)]), view(walls=[(0, 1)])]
    obs = torch.stack(views).unsqueeze(0)
    features = torch.zeros(1, 4, 9)
    features[0, :, RIGHT] = 1
    td = TensorDict(
        {"team0": TensorDict({"observation": obs, "features": features}, batch_size=(1, 4))},
        batch_size=(1,),
    )
    explorer = EmptyViewExplorer(
        _Constant(DOWN), group="team0", view_radius=RADIUS, turn_probability=0.0
    )
    actions = explorer(td)["team0", "action"][0].tolist()
    # sees a landmark / standing on one: the policy's DOWN; empty views: keep moving RIGHT, or
    # turn to an open direction (not RIGHT, walled) when blocked.
    assert actions[:3] == [DOWN, RIGHT, DOWN]
    assert actions[3] in (UP, DOWN, LEFT)


def test_empty_view_option_needs_a_formation_env():
    from phalanx.envs.battle import BattleEnv
    from phalanx.losses import ALGOS

    env = BattleEnv(num_envs=1, height=8, width=8, n_per_team=2, view_radius=1, max_steps=5)
    algo = ALGOS["ddqn"]()
    algo.exploration.empty_view = "explore"
    with pytest.raises(ValueError, match="empty_view=explore needs a formation env"):
        algo.build(env=env, group="red")
    algo.exploration.empty_view = "sometimes"
    with pytest.raises(ValueError, match="empty_view must be one of.*'sometimes'"):
        algo.build(env=env, group="red")


@pytest.mark.parametrize("empty_view", ["explore", "search"])
def test_empty_view_learner_acts_and_trains_on_formation(empty_view):
    from phalanx.losses import ALGOS

    env = FormationEnv(num_envs=2, height=8, width=8, n_landmarks=3, view_radius=1, max_steps=6)
    algo = ALGOS["mapf_dqn"]()
    algo.exploration.empty_view = empty_view
    algo.hidden_sizes = [8]
    learner = algo.build(env=env, group="team0")
    rollout = env.rollout(6, learner.policy(explore=True), break_when_any_done=False)
    assert isinstance(learner.policy(explore=False), EmptyViewExplorer)
    assert rollout["team0", "action"].shape == (2, 6, 3)
    learner.extend(rollout)
    learner.update(frames_seen=12)
    learner.load_state_dict(learner.state_dict())


def test_reachable_in_view_floods_around_walls_not_through_them():
    side = 5
    free = torch.ones(side * side, dtype=torch.bool)
    # a wall across row 1 with a gap at column 4; row 3 closed off from the centre entirely
    for col in range(4):
        free[1 * side + col] = False
    for col in range(side):
        free[3 * side + col] = False
    reached = reachable_in_view(free.unsqueeze(0), side)[0].view(side, side)
    assert reached[0, 0] and reached[0, 4] and reached[2, 0]  # round the wall via the gap
    assert not reached[1, 0] and not reached[4, 2] and not reached[3, 2]  # walls and behind
    assert reached[2, 2]  # the centre itself


def _cut_off_view() -> torch.Tensor:
    """A free landmark up and to the right, behind a row of walls and an agent across the view."""
    walls = [(-1, d_col) for d_col in (-2, -1, 1, 2)]
    return view(landmarks=[(-2, 2)], walls=walls, agents=[(-1, 0)])


def test_reachable_only_treats_a_cut_off_landmark_as_not_seen():
    plain = GreedyFormationPolicy(group="team0", view_radius=RADIUS, seed=0)
    reachable = GreedyFormationPolicy(
        group="team0", view_radius=RADIUS, reachable_only=True, seed=0
    )
    behind_one_wall = view(landmarks=[(-2, 2)], walls=[(-1, 1), (-1, 2)])
    obs = torch.stack([_cut_off_view(), behind_one_wall])
    last = torch.tensor([LEFT, LEFT])
    # plain: the landmark draws both agents right, toward the wall; reachable_only: the first
    # one explores along its last move, the second still walks round the wall's end
    assert plain.act(obs, last).tolist() == [RIGHT, RIGHT]
    assert reachable.act(obs, last).tolist() == [LEFT, RIGHT]
    assert reachable.explore_empty(obs, last)[0].tolist() == [True, False]
    assert plain.explore_empty(obs, last)[0].tolist() == [False, False]


@pytest.mark.parametrize("empty_view, expected", [("explore", DOWN), ("explore_unreachable", LEFT)])
def test_explore_unreachable_learner_walks_away_from_a_cut_off_landmark(empty_view, expected):
    from phalanx.losses import ALGOS

    env = FormationEnv(
        num_envs=1, height=8, width=8, n_landmarks=3, view_radius=RADIUS, max_steps=6
    )
    algo = ALGOS["ddqn"]()
    algo.exploration.empty_view = empty_view
    algo.hidden_sizes = [8]
    policy = algo.build(env=env, group="team0").policy(explore=False)
    assert isinstance(policy, EmptyViewExplorer)
    policy.policy = _Constant(DOWN)
    policy.rules.turn_probability = 0.0
    features = torch.zeros(1, 1, 9)
    features[..., LEFT] = 1
    entries = {"observation": _cut_off_view().view(1, 1, 3, SIDE, SIDE), "features": features}
    td = TensorDict({"team0": TensorDict(entries, batch_size=(1, 1))}, batch_size=(1,))
    # the Q-policy keeps the agent that sees a landmark; explore_unreachable walks it away
    assert policy(td)["team0", "action"].item() == expected


# ------------------------------------------------------------------- the view memory (search)


def _memory(height=7, width=7, radius=1):
    """A ViewMemory of one agent that has seen the whole grid, open everywhere."""
    from phalanx.modules.greedy import ViewMemory

    memory = ViewMemory(view_radius=radius)
    memory.allocate(1, height, width, torch.device("cpu"))
    memory.maps[0] = True  # seen (the padding too; it never counts)
    return memory, radius


def _plan(memory, at, open_step=(True, True, True, True)) -> int:
    return memory.steps(torch.tensor([0]), torch.tensor([at]), torch.tensor([open_step])).item()


def test_memory_walks_round_a_remembered_wall_to_a_remembered_landmark():
    memory, k = _memory()
    memory.maps[2, 0, 1 + k, 5 + k] = True  # a free landmark at (1, 5)
    assert _plan(memory, (1, 1)) == RIGHT  # straight there while the way is open
    memory.maps[1, 0, k : k + 6, 3 + k] = True  # a wall down column 3, open only at row 6
    assert _plan(memory, (1, 1)) == DOWN  # the short way round: down to row 6, across, up
    memory.maps[1, 0, 6 + k, 3 + k] = True  # the gap closed too: nothing reachable
    assert _plan(memory, (1, 1)) == STAY


def test_memory_heads_for_the_nearest_never_seen_cell():
    memory, k = _memory()
    memory.maps[0, 0, 6 + k, 0 + k] = False  # (6, 0) never seen; everything else seen, empty
    assert _plan(memory, (3, 0)) == DOWN
    # a never-seen cell nearer than a remembered landmark wins
    memory.maps[2, 0, 0 + k, 0 + k] = True
    assert _plan(memory, (5, 0)) == DOWN
    assert _plan(memory, (1, 0)) == UP
    # a move blocked right now is not taken: no other one gets closer, so none is planned (the
    # explorer then takes its exploring move; in play the blocker is in memory, planned round)
    assert _plan(memory, (1, 0), open_step=(False, True, True, True)) == STAY


def test_memory_writes_views_at_positions_and_forgets_at_episode_start():
    from phalanx.modules.greedy import ViewMemory

    memory = ViewMemory(view_radius=1)
    walls = torch.zeros(2, 9, dtype=torch.bool)
    agents, landmarks = walls.clone(), walls.clone()
    landmarks[0, 2] = True  # agent 0 sees a landmark up and to the right of it
    agents[1, 7] = True  # agent 1 sees another agent below it
    positions = torch.tensor([[2, 2], [4, 4]])
    memory.update(torch.tensor([True, True]), positions, walls, agents, landmarks, (6, 6))
    seen, blocked, marks = memory.maps
    # padded coordinates: cell (r, c) is [r + 1, c + 1]; a view covers [r, r + 2] x [c, c + 2]
    assert seen[0, 2:5, 2:5].all() and seen[0].sum() == 9
    assert marks[0].nonzero().tolist() == [[2, 4]]  # cell (1, 3)
    assert blocked[1].nonzero().tolist() == [[6, 5]]  # cell (5, 4)
    at = torch.tensor([[0, 0], [4, 4]])
    memory.update(torch.tensor([True, False]), at, walls, agents, walls, (6, 6))
    assert seen[0].sum() == 9 and seen[0, 0:3, 0:3].all()  # agent 0 forgot its old view
    assert blocked[1].any() and not marks[1].any()  # agent 1 kept its memory
    memory.update(torch.tensor([False, False]), at, walls, agents, walls, (8, 5))
    assert memory.maps.shape == (3, 2, 10, 7) and memory.maps[0].sum() == 18  # a new grid


def test_search_memory_follows_the_grid_of_each_env_and_serves_the_greedy_bot():
    from phalanx.losses import ALGOS

    from phalanx.evaluation import run_episodes

    env = FormationEnv(num_envs=2, height=10, width=10, n_landmarks=4, view_radius=1, max_steps=8)
    algo = ALGOS["ddqn"]()
    algo.exploration.empty_view = "search"
    algo.hidden_sizes = [8]
    policy = algo.build(env=env, group="team0").policy(explore=True)
    assert "grid_width" in policy.in_keys and "episode_step" in policy.in_keys
    env.rollout(8, policy, break_when_any_done=False)
    assert policy.memory.maps.shape == (3, 8, 12, 12)  # 2 envs x 4 agents, padded 10x10
    # the same policy on a larger grid (evaluation envs may differ from the training env)
    bigger = FormationEnv(num_envs=1, height=12, width=9, n_landmarks=4, view_radius=1, max_steps=3)
    bigger.rollout(3, policy)
    assert policy.memory.maps.shape == (3, 4, 14, 11)
    greedy = ALGOS["greedy"](search=True).build(env=env, group="team0").policy(explore=False)
    assert isinstance(greedy, EmptyViewExplorer) and greedy.rules.reachable_only
    fields, _ = run_episodes(env, greedy, 2)
    assert 0.0 <= fields["coverage"] <= 1.0 and fields["episodes"] == 2.0
    # the wrapped bot's generator is the learner's: seeded evaluations restart it
    from phalanx.evaluation import seeded_evaluation

    learner = ALGOS["greedy"](search=True).build(env=env, group="team0")
    cpu, draws = torch.device("cpu"), []
    for _ in range(2):
        with seeded_evaluation({"team0": learner}, 7, cpu):
            draws.append(torch.rand(1, generator=learner.module._generator(cpu)).item())
    assert draws[0] == draws[1] and learner.state_dict()["generators"]


def test_search_needs_the_episode_step_of_a_formation_env():
    from phalanx.modules.greedy import view_memory

    class _NoGrid:
        observation_spec = {"coverage": None, "episode_step": None}
        view_radius = 2

    with pytest.raises(ValueError, match="_NoGrid writes no root 'grid_height'"):
        view_memory(_NoGrid())
