"""The greedy formation bot: each decision rule on crafted views, and better than random."""

from __future__ import annotations

import pytest
import torch
from phalanx.envs.formation import FormationEnv
from phalanx.modules.greedy import GreedyFormationPolicy
from tensordict import TensorDict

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
