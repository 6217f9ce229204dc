"""The greedy formation bot: each decision rule on crafted views, and better than random."""

from __future__ import annotations

import pytest
import torch
from phalanx.envs.formation import FormationEnv
from phalanx.modules.assist import EmptyViewExplorer, make_assist
from phalanx.modules.greedy import GreedyFormationPolicy, reachable_in_view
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
        {
            "team0": TensorDict(
                {
                    "observation": obs,
                    "features": features,
                    "last_action": torch.full((1, 4), RIGHT),
                },
                batch_size=(1, 4),
            )
        },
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


@pytest.mark.parametrize("assist, expected", [("explore", DOWN), ("explore_unreachable", LEFT)])
def test_explore_unreachable_assist_walks_away_from_a_cut_off_landmark(assist, expected):
    env = FormationEnv(
        num_envs=1, height=8, width=8, n_landmarks=3, view_radius=RADIUS, max_steps=6
    )
    policy = make_assist(_Constant(DOWN), kind=assist, env=env, group="team0")
    assert isinstance(policy, EmptyViewExplorer)
    policy.rules.turn_probability = 0.0
    features = torch.zeros(1, 1, 9)
    features[..., LEFT] = 1
    entries = {
        "observation": _cut_off_view().view(1, 1, 3, SIDE, SIDE),
        "features": features,
        "last_action": torch.full((1, 1), LEFT),
    }
    td = TensorDict({"team0": TensorDict(entries, batch_size=(1, 1))}, batch_size=(1,))
    # the Q-policy keeps the agent that sees a landmark; explore_unreachable walks it away
    assert policy(td)["team0", "action"].item() == expected
