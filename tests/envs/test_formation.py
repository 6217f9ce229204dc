"""FormationEnv: specs, one test per rule on scripted layouts, invariants, seeding, resets."""

from __future__ import annotations

import pytest
import torch
from phalanx.envs.formation import COMMIT_REWARD, STEP_REWARD, FormationEnv, parse_layout
from phalanx.envs.grid import local_views
from torchrl.envs.utils import check_env_specs

STAY, UP, DOWN, LEFT, RIGHT = range(5)


def make(layout: str, **kwargs) -> FormationEnv:
    options = {"num_envs": 1, "view_radius": 1, "max_steps": 50, "seed": 0}
    options.update(kwargs)
    return FormationEnv(layout=layout, **options)


def act(env: FormationEnv, td, actions):
    """One step with ``actions`` for sub-env 0 (a list, one per agent); returns ``next``."""
    td.set(("team0", "action"), torch.tensor([actions]))
    return env.step(td)["next"]


def cells(env: FormationEnv) -> list[tuple[int, int]]:
    return [tuple(p) for p in env.positions[0].tolist()]


def reward(td) -> list[float]:
    return td["team0", "reward"][0, :, 0].tolist()


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"n_teams": 3},
        {"history": True},
        {"n_teams": 2, "obstacle_density": 0.1},
        {"approach_reward": 1.0},
        {"memory": True, "history": True, "n_teams": 2},
    ],
)
def test_check_env_specs(kwargs):
    env = FormationEnv(
        num_envs=2, height=8, width=9, n_agents=6, view_radius=2, max_steps=10, seed=0, **kwargs
    )
    check_env_specs(env)
    channels = (3 if env.n_teams == 1 else env.n_teams + 3) * (2 if env.history else 1)
    channels += 2 if env.memory else 0
    shape = env.observation_spec["team0", "observation"].shape
    assert shape == (2, env.agent_counts[0], channels, 5, 5)


def test_moves_in_four_directions_and_stay():
    env = make(".....\n..A..\n.....\nL....")
    td = env.reset()
    assert cells(env) == [(1, 2)]
    for action, expected in [(UP, (0, 2)), (DOWN, (1, 2)), (LEFT, (1, 1)), (RIGHT, (1, 2))]:
        td = act(env, td, [action])
        assert cells(env) == [expected]
    td = act(env, td, [STAY])
    assert cells(env) == [(1, 2)]
    assert td["team0", "features"][0, 0, :5].tolist() == [1, 0, 0, 0, 0]


def test_border_and_walls_block():
    env = make("A#.\n...\n..L")
    td = env.reset()
    for action in (UP, LEFT, RIGHT):
        td = act(env, td, [action])
        assert cells(env) == [(0, 0)]
    td = act(env, td, [DOWN])
    assert cells(env) == [(1, 0)]


def test_move_into_occupied_cell_fails_even_if_occupant_leaves():
    env = make("AA.\n...\nL..")
    td = env.reset()
    act(env, td, [RIGHT, RIGHT])
    assert cells(env) == [(0, 0), (0, 2)]


def test_contested_cell_exactly_one_mover_chosen_by_seed():
    winners = set()
    for seed in range(12):
        env = make("A.A\n...\nL..", seed=seed)
        td = env.reset()
        act(env, td, [RIGHT, LEFT])
        after = cells(env)
        assert sorted(after) in ([(0, 0), (0, 1)], [(0, 1), (0, 2)])
        winners.add(after.index((0, 1)))
    assert winners == {0, 1}


def test_commit_rewards_once_then_frozen_and_done():
    env = make("AL.\n...\nA.L")
    td = env.reset()
    td = act(env, td, [RIGHT, STAY])
    assert cells(env)[0] == (0, 1)
    assert not td["team0", "committed"][0, 0]
    assert reward(td) == pytest.approx([STEP_REWARD, STEP_REWARD])
    td = act(env, td, [STAY, UP])
    assert td["team0", "committed"][0].tolist() == [True, False]
    assert td["team0", "terminated"][0, :, 0].tolist() == [True, False]
    assert td["team0", "done"][0, :, 0].tolist() == [True, False]
    assert reward(td) == pytest.approx([COMMIT_REWARD, STEP_REWARD])
    assert td["coverage"].item() == 0.5 and not td["done"].item()


def test_committed_agent_is_frozen_and_blocks_its_cell():
    env = make("AL.\n...\nA.L")
    td = env.reset()
    td = act(env, td, [RIGHT, STAY])
    td = act(env, td, [STAY, UP])
    assert td["team0", "committed"][0].tolist() == [True, False]
    for actions in ([DOWN, RIGHT], [LEFT, STAY], [STAY, STAY]):
        td = act(env, td, actions)
        assert cells(env)[0] == (0, 1)
        assert reward(td)[0] == 0.0
        assert td["team0", "committed"][0, 0]
    assert cells(env)[1] == (1, 1)  # right below the committed agent, which blocks its cell
    td = act(env, td, [STAY, UP])
    assert cells(env)[1] == (1, 1)


def test_step_penalty_for_uncommitted_agents_only():
    env = make("AL\n..\nA.\n.L")
    td = env.reset()
    td = act(env, td, [RIGHT, STAY])
    td = act(env, td, [STAY, STAY])
    assert reward(td) == pytest.approx([COMMIT_REWARD, STEP_REWARD])
    for _ in range(3):
        td = act(env, td, [STAY, UP])
        assert reward(td) == pytest.approx([0.0, STEP_REWARD])
        assert td["team0", "features"][0, 1, 5].item() == pytest.approx(STEP_REWARD)


def test_staying_off_a_landmark_or_moving_onto_one_does_not_commit():
    env = make("A.L\n...")
    td = env.reset()
    td = act(env, td, [STAY])
    td = act(env, td, [RIGHT])
    td = act(env, td, [RIGHT])
    assert cells(env) == [(0, 2)]
    assert not td["team0", "committed"].any()
    assert reward(td) == pytest.approx([STEP_REWARD])


def test_coverage_counts_committed_landmarks():
    env = make("AL.L\n....\nA...\nA...")
    td = env.reset()
    assert td["coverage"].item() == 0.0
    td = act(env, td, [RIGHT, STAY, STAY])
    td = act(env, td, [STAY, STAY, STAY])
    assert td["coverage"].item() == 0.5
    assert td["n_committed"].item() == 1.0
    assert not td["done"].item()


@pytest.mark.parametrize(("threshold", "expected"), [(0.5, 1.0), (0.6, 0.0)])
def test_success_threshold_at_episode_end(threshold, expected):
    env = make("AL.L\n...A", max_steps=3, success_threshold=threshold)
    td = env.reset()
    td = act(env, td, [RIGHT, STAY])
    td = act(env, td, [STAY, STAY])
    assert td["coverage"].item() == 0.5 and td["success"].item() == 0.0
    td = act(env, td, [STAY, LEFT])
    assert td["truncated"].item() and not td["terminated"].item()
    assert td["success"].item() == expected


def test_terminated_when_every_landmark_is_covered():
    env = make("AL\nA.\nA.")
    td = env.reset()
    td = act(env, td, [RIGHT, UP, UP])
    td = act(env, td, [STAY, UP, UP])
    assert td["terminated"].item() and not td["truncated"].item()
    assert td["team0", "terminated"][0, :, 0].tolist() == [True, True, True]


def test_terminated_when_every_agent_is_committed():
    env = make("AL.L\n....")
    td = env.reset()
    td = act(env, td, [RIGHT])
    td = act(env, td, [STAY])
    assert td["terminated"].item()
    assert td["coverage"].item() == 0.5


def test_the_last_steps_reward_survives_the_reset_that_follows_it():
    """A collector resets a finished sub-env before it stores the step: the stored reward of
    the episode's last step (a commit that ends it, a step cut at ``max_steps``) must not be
    the reset's."""
    env = make("AL.L\n....", num_envs=2, max_steps=2)
    td = env.reset()
    td.set(("team0", "action"), torch.tensor([[RIGHT], [UP]]))
    _, td = env.step_and_maybe_reset(td)
    td.set(("team0", "action"), torch.tensor([[STAY], [STAY]]))
    out, _ = env.step_and_maybe_reset(td)  # sub-env 0 commits and ends, 1 is cut at step 2
    assert out["next", "done"].squeeze(-1).tolist() == [True, True]
    expected = torch.tensor([COMMIT_REWARD, STEP_REWARD])
    torch.testing.assert_close(out["next", "team0", "reward"][:, 0, 0], expected)
    torch.testing.assert_close(out["next", "team0", "features"][:, 0, 5], expected)


def test_truncated_at_max_steps():
    env = make("A..\n..L", max_steps=3)
    td = env.reset()
    for step in range(3):
        td = act(env, td, [STAY])
        assert td["truncated"].item() == (step == 2)
        assert td["team0", "truncated"][0, 0, 0].item() == (step == 2)
    assert not td["terminated"].item() and td["done"].item()


def test_team_reward_shares_coverage_gain():
    env = make("AL\n..\nA.\n.L", team_reward=4.0)
    td = env.reset()
    td = act(env, td, [RIGHT, STAY])
    td = act(env, td, [STAY, STAY])
    # one of two landmarks covered: every acting teammate gets 4.0 * 1/2 on top
    assert reward(td) == pytest.approx([COMMIT_REWARD + 2.0, STEP_REWARD + 2.0])
    td = act(env, td, [STAY, STAY])
    assert reward(td) == pytest.approx([0.0, STEP_REWARD])


def test_approach_reward_is_the_change_of_the_view_distance_potential():
    # k = 3: views are 7 x 7 and phi = -d / 7 (-1 with no landmark in view). Agent 0 starts
    # 3 cells left of the landmark; agent 1, at (2, 7), sees it only from column 6 (d = 5).
    env = make("A..L....\n........\n.......A", view_radius=3, approach_reward=7.0)
    steps = [
        ([RIGHT, STAY], [1.0, 0.0]),  # agent 0: d 3 -> 2; agent 1: nothing in view
        ([UP, LEFT], [0.0, 2.0]),  # agent 0 bumps the border; agent 1: phi -1 -> -5/7
        ([LEFT, STAY], [-1.0, 0.0]),  # moving away costs what approaching paid
        ([RIGHT, RIGHT], [1.0, -2.0]),
        ([RIGHT, STAY], [1.0, 0.0]),
        ([RIGHT, STAY], [1.0, 0.0]),  # agent 0 on the landmark: d = 0
    ]
    td = env.reset()
    for actions, shaping in steps:
        td = act(env, td, actions)
        assert reward(td) == pytest.approx([STEP_REWARD + extra for extra in shaping])
    td = act(env, td, [STAY, LEFT])  # commit: phi = 0 = phi on the landmark, nothing extra;
    # the landmark is taken in the same step, so agent 1 still sees none at column 6
    assert reward(td) == pytest.approx([COMMIT_REWARD, STEP_REWARD])
    td = act(env, td, [STAY, STAY])
    assert reward(td) == pytest.approx([0.0, STEP_REWARD])


def test_without_approach_reward_moving_closer_earns_nothing():
    env = make("A..L....\n........\n.......A", view_radius=3)  # the layout of the test above
    td = env.reset()
    for actions in ([RIGHT, STAY], [UP, LEFT], [LEFT, STAY], [RIGHT, RIGHT]):
        td = act(env, td, actions)
        assert reward(td) == pytest.approx([STEP_REWARD, STEP_REWARD])


def test_idle_reward_charges_a_searching_agent_that_ends_where_it_started():
    # step 1: agent 0 stays off a landmark (charged), agent 1 walks onto its landmark (not);
    # step 2: agent 0 walks into the border (charged), agent 1 commits (not);
    # step 3: agent 0 walks (not charged), a committed agent is never charged.
    env = make("A..\n...\nL.L\n..A", idle_reward=-0.25)
    td = env.reset()
    td = act(env, td, [STAY, UP])
    assert reward(td) == pytest.approx([STEP_REWARD - 0.25, STEP_REWARD])
    td = act(env, td, [LEFT, STAY])
    assert reward(td) == pytest.approx([STEP_REWARD - 0.25, COMMIT_REWARD])
    td = act(env, td, [DOWN, STAY])
    assert reward(td) == pytest.approx([STEP_REWARD, 0.0])
    without = make("A..\n...\nL.L\n..A")
    td = act(without, without.reset(), [STAY, UP])
    assert reward(td) == pytest.approx([STEP_REWARD, STEP_REWARD])


@pytest.mark.parametrize("name", ["team_reward", "approach_reward", "idle_reward"])
def test_reward_terms_must_be_finite(name):
    with pytest.raises(ValueError, match=f"{name} must be a finite number, got nan"):
        make("AL", **{name: float("nan")})


def test_each_team_sees_only_its_own_landmarks():
    shape = torch.zeros(3, 8, dtype=torch.bool)
    shape[:, 1] = True
    shape[:, 6] = True
    env = FormationEnv(
        num_envs=1, height=3, width=8, n_agents=6, shape=shape, n_teams=2, view_radius=8,
        max_steps=5, seed=0,
    )  # fmt: skip
    td = env.reset()
    maps = env.landmark_maps(0)
    assert maps[0][:, 1].all() and maps[1][:, 6].all() and maps.sum() == 6
    positions = env.positions[0]
    for team, group in enumerate(("team0", "team1")):
        obs = td[group, "observation"][0]
        assert obs.shape[1] == 5  # walls, own agents, own landmarks, other team, other landmarks
        own_col, other_col = (1, 6) if team == 0 else (6, 1)
        for index, view in enumerate(obs):
            row, col = positions[env.agent_teams == team][index].tolist()
            own = view[2].nonzero() + torch.tensor([row - 8, col - 8])
            other = view[4].nonzero() + torch.tensor([row - 8, col - 8])
            assert own[:, 1].tolist() == [own_col] * 3
            assert other[:, 1].tolist() == [other_col] * 3
            assert view[3].sum() == 3  # the other team's three agents


def test_covered_landmark_disappears_from_views():
    env = make("AL\n..")
    td = env.reset()
    td = act(env, td, [RIGHT])
    assert td["team0", "observation"][0, 0, 2, 1, 1] == 1
    td = act(env, td, [STAY])
    assert td["team0", "observation"][0, 0, 2].sum() == 0
    assert td["team0", "observation"][0, 0, 1, 1, 1] == 1


def test_observation_planes_and_features_of_a_layout():
    env = make("#A.\n.AL\n...", view_radius=1)
    td = env.reset()
    obs = td["team0", "observation"][0, 0]
    assert obs[0].tolist() == [[1, 1, 1], [1, 0, 0], [0, 0, 0]]
    assert obs[1].tolist() == [[0, 0, 0], [0, 1, 0], [0, 1, 0]]
    assert obs[2].tolist() == [[0, 0, 0], [0, 0, 0], [0, 0, 1]]
    features = td["team0", "features"][0, 1]
    assert features[6:8].tolist() == pytest.approx([1 / 3, 1 / 3])
    assert features[8].item() == pytest.approx(1 / 9)


def test_without_position_features_an_agent_is_not_told_where_it_is():
    env = make("#A.\n.AL\n...", view_radius=1, position_features=False)
    td = env.reset()
    assert td["team0", "features"][0, :, 6:8].abs().sum() == 0
    assert td["team0", "position"][0, 1].tolist() == [1, 1]  # the assists still read it
    td = act(env, td, [DOWN, RIGHT])
    features = td["team0", "features"][0]
    assert features[:, 6:8].abs().sum() == 0
    assert features[0, :5].tolist() == [0, 0, 1, 0, 0]
    assert features[1, :5].tolist() == [0, 0, 0, 0, 1]


def test_history_stacks_the_previous_frame():
    env = FormationEnv(
        num_envs=2, height=7, width=7, n_agents=5, view_radius=2, max_steps=20, history=True,
        seed=1,
    )  # fmt: skip
    td = env.reset()
    obs = td["team0", "observation"]
    assert torch.equal(obs[:, :, :3], obs[:, :, 3:])
    for _ in range(4):
        td = env.step(env.rand_action(td))["next"]
        new = td["team0", "observation"]
        assert torch.equal(new[:, :, 3:], obs[:, :, :3])
        obs = new


def test_history_frames_stacks_newest_first_and_shifts_one_frame_per_step():
    env = FormationEnv(
        num_envs=2, height=7, width=7, n_agents=5, view_radius=2, max_steps=20, history=True,
        history_frames=3, seed=1,
    )  # fmt: skip
    assert env.n_frames == 3
    td = env.reset()
    obs = td["team0", "observation"]
    assert obs.shape[-3] == 9
    assert torch.equal(obs[:, :, :3], obs[:, :, 3:6]) and torch.equal(obs[:, :, :3], obs[:, :, 6:])
    frames = [obs[:, :, :3]] * 3
    for _ in range(4):
        td = env.step(env.rand_action(td))["next"]
        new = td["team0", "observation"]
        frames = [new[:, :, :3], *frames[:2]]
        assert torch.equal(new, torch.cat(frames, 2))


@pytest.mark.parametrize("frames", [1, 0, 2.5, True])
def test_history_frames_below_two_is_refused(frames):
    with pytest.raises(ValueError, match="history_frames must be an integer >= 2"):
        FormationEnv(
            num_envs=1, height=7, width=7, n_agents=3, view_radius=1, max_steps=5, history=True,
            history_frames=frames,
        )  # fmt: skip


def rollout_checked(seed: int, steps: int = 200) -> None:
    env = FormationEnv(
        num_envs=3, height=9, width=10, n_agents=14, n_landmarks=16, n_teams=2, view_radius=2,
        max_steps=steps + 1, obstacle_density=0.15, seed=seed,
    )  # fmt: skip
    td = env.reset()
    generator = torch.Generator().manual_seed(seed)
    coverage = td["coverage"].clone()
    committed = torch.zeros(3, 14, dtype=torch.bool)
    positions = env.positions
    owner = torch.stack([env.landmark_maps(b).view(2, -1) for b in range(3)])
    allowed = torch.tensor([STEP_REWARD, 0.0, COMMIT_REWARD])
    for _ in range(steps):
        for group, n in zip(env.groups, env.agent_counts, strict=True):
            td.set((group, "action"), torch.randint(0, 5, (3, n), generator=generator))
        td = env.step(td)["next"]
        pos = env.positions
        flat = pos[..., 0] * env.width + pos[..., 1]
        assert (flat.sort(1).values.diff(dim=1) > 0).all(), "two agents share a cell"
        assert not env.walls.view(3, -1).gather(1, flat).any(), "an agent stands in a wall"
        assert (td["coverage"] >= coverage).all(), "coverage fell"
        now = torch.cat([td[group, "committed"] for group in env.groups], dim=1)
        assert (now >= committed).all()
        assert torch.equal(pos[committed], positions[committed]), "a committed agent moved"
        on_own = owner.gather(2, flat.unsqueeze(1).expand(3, 2, 14))
        on_own = on_own.gather(1, env.agent_teams.expand(3, 1, 14)).squeeze(1)
        assert on_own[now].all(), "committed off its own team's landmark"
        rewards = torch.cat([td[group, "reward"] for group in env.groups], dim=1).view(-1)
        assert torch.isclose(rewards.unsqueeze(1), allowed).any(1).all()
        assert td["n_committed"].tolist() == now.sum(1).float().tolist()
        coverage, committed, positions = td["coverage"].clone(), now, pos
        if td["done"].any():
            break


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_invariants_under_random_actions(seed):
    rollout_checked(seed)


def test_seeded_determinism():
    def rollout(seed):
        env = FormationEnv(
            num_envs=2, height=8, width=8, n_agents=7, n_teams=2, view_radius=2, max_steps=30,
            obstacle_density=0.1, seed=seed,
        )  # fmt: skip
        generator = torch.Generator().manual_seed(5)
        td = env.reset()
        frames = []
        for _ in range(25):
            for group, n in zip(env.groups, env.agent_counts, strict=True):
                td.set((group, "action"), torch.randint(0, 5, (2, n), generator=generator))
            td = env.step(td)["next"]
            frames.append(td.clone())
        return torch.stack(frames)

    first, second, other = rollout(3), rollout(3), rollout(4)
    assert (first == second).all()
    assert not (first["team0", "observation"] == other["team0", "observation"]).all()


def test_partial_reset_keeps_other_sub_envs():
    env = FormationEnv(num_envs=2, height=8, width=8, n_agents=6, view_radius=2, max_steps=50)
    td = env.reset()
    generator = torch.Generator().manual_seed(0)
    for _ in range(5):
        td.set(("team0", "action"), torch.randint(0, 5, (2, 6), generator=generator))
        td = env.step(td)["next"]
    before_pos, before_maps = env.positions, env.landmark_maps(1)
    landmarks0 = env.landmark_maps(0)
    assert td["episode_step"].tolist() == [5.0, 5.0]
    td.set("_reset", torch.tensor([[True], [False]]))
    out = env.reset(td)
    assert torch.equal(env.positions[1], before_pos[1])
    assert torch.equal(env.landmark_maps(1), before_maps)
    assert not torch.equal(env.landmark_maps(0), landmarks0)
    assert not out["done"].any()
    assert env.step_count.tolist() == [0, 5]
    # the root episode_step (what memory policies read) restarts with the reset sub-env only
    assert out["episode_step"].tolist() == [0.0, 5.0]
    assert out["grid_height"].tolist() == out["grid_width"].tolist() == [8.0, 8.0]


def test_random_shape_changes_between_resets_with_exact_count():
    env = FormationEnv(num_envs=2, height=12, width=12, n_landmarks=9, view_radius=1, max_steps=5)
    assert env.n_agents == 9
    env.reset()
    first = torch.stack([env.landmark_maps(b) for b in range(2)])
    env.reset()
    second = torch.stack([env.landmark_maps(b) for b in range(2)])
    assert first.view(2, -1).sum(1).tolist() == [9, 9] == second.view(2, -1).sum(1).tolist()
    assert not torch.equal(first[0], first[1])
    assert not torch.equal(first, second)


def test_named_shape_sets_agent_count_and_splits_teams():
    env = FormationEnv(num_envs=1, height=20, width=20, shape="x", n_teams=2, view_radius=2,
                       max_steps=5)  # fmt: skip
    env.reset()
    maps = env.landmark_maps(0)
    assert env.n_agents == env.n_landmarks == int(maps.sum())
    assert abs(int(maps[0].sum()) - int(maps[1].sum())) <= 1
    left = maps[0].nonzero()[:, 1].max()
    right = maps[1].nonzero()[:, 1].min()
    assert left <= right  # spatial split: team 0 owns the left part


def test_layout_parsing_and_reading_order():
    walls, landmarks, agents = parse_layout("""
        #.A
        A.L
    """)
    assert walls.tolist() == [[True, False, False], [False, False, False]]
    assert landmarks.nonzero().tolist() == [[1, 2]]
    assert agents.tolist() == [[0, 2], [1, 0]]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"layout": "A.x\n..L"}, "'x'"),
        ({"layout": "A..\n.L"}, "row 1"),
        ({"layout": "...\n..L"}, "no agent"),
        ({"layout": "A.L", "n_teams": 2}, "n_teams=2"),
        ({"height": 0, "width": 5}, "height"),
        ({"height": 5, "width": -2}, "width"),
        ({"height": 4, "width": 4, "n_agents": 17}, "17"),
        ({"height": 4, "width": 4, "view_radius": -1}, "-1"),
        ({"height": 4, "width": 4, "max_steps": 0}, "max_steps"),
        ({"height": 4, "width": 4, "shape": "triangle"}, "triangle"),
        ({"height": 4, "width": 4, "shape": torch.ones(5, 3, dtype=torch.bool)}, "5x3"),
        ({"height": 4, "width": 4, "obstacle_density": 1.5}, "1.5"),
        ({"height": 4, "width": 4, "n_teams": 0}, "n_teams"),
        ({"height": 4, "width": 4, "n_landmarks": 17}, "17"),
        ({"height": 4, "width": 4, "n_agents": 3, "n_teams": 4}, "4 teams"),
        ({"num_envs": 0, "height": 4, "width": 4}, "num_envs"),
    ],
)
def test_bad_input_raises_a_clear_value_error(kwargs, message):
    options = {"num_envs": 1, "view_radius": 1, "max_steps": 5}
    options.update(kwargs)
    with pytest.raises(ValueError, match=message):
        FormationEnv(**options)


def test_render_draws_the_sub_env():
    env = make("AL.\n...", view_radius=1)
    td = env.reset()
    frame = env.render()
    assert frame.shape[2] == 3 and frame.dtype.name == "uint8"
    assert frame.shape[0] * 3 == frame.shape[1] * 2
    act(env, td, [DOWN])
    assert not (env.render() == frame).all()


def test_layout_without_landmarks_takes_them_from_shape():
    layout = "A.#.\n....\n#..A"
    env = make(layout)
    env.reset()
    maps = env.landmark_maps(0)[0]
    assert maps.sum() == 2 and not (maps & env.walls[0]).any()
    shape = torch.tensor([[1, 1], [0, 1]])
    env = make(layout, shape=shape)
    env.reset()
    assert env.landmark_maps(0)[0].nonzero().tolist() == [[0, 1], [1, 2]]  # (0, 2) is a wall
    with pytest.raises(ValueError, match="not both"):
        make("AL.", shape="x")


def test_obstacles_are_redrawn_at_each_reset_off_landmarks():
    env = FormationEnv(
        num_envs=2, height=10, width=10, n_landmarks=12, n_agents=8, view_radius=1,
        max_steps=5, obstacle_density=0.2, seed=0,
    )  # fmt: skip
    env.reset()
    first = env.walls
    assert first.view(2, -1).sum(1).tolist() == [20, 20]
    for index in range(2):
        assert not (env.landmark_maps(index)[0] & first[index]).any()
    env.reset()
    assert not torch.equal(env.walls, first)


def reference_views(env: FormationEnv, td, team: int) -> torch.Tensor:
    """Views of ``team``'s agents rebuilt from the public state with the plain grid kernel."""
    batch, height, width, teams = env.num_envs, env.height, env.width, env.n_teams
    positions, owners = env.positions, env.agent_teams
    committed = torch.cat([td[group, "committed"] for group in env.groups], dim=1)
    maps = torch.stack([env.landmark_maps(b) for b in range(batch)])  # [B, T, H, W]
    agents = torch.zeros(batch, teams, height, width, dtype=torch.bool)
    covered = torch.zeros(batch, height, width, dtype=torch.bool)
    for b in range(batch):
        agents[b, owners, positions[b, :, 0], positions[b, :, 1]] = True
        covered[b, positions[b, committed[b], 0], positions[b, committed[b], 1]] = True
    free = maps & ~covered.unsqueeze(1)
    others = [t for t in range(teams) if t != team]
    planes = [env.walls, agents[:, team], free[:, team], *[agents[:, t] for t in others]]
    if teams > 1:
        planes.append(free[:, others].any(1))
    planes = torch.stack(planes, dim=1).to(torch.uint8)
    outside = torch.zeros(planes.shape[1], dtype=torch.uint8)
    outside[0] = 1
    return local_views(planes, positions[:, owners == team], env.view_radius, outside)


@pytest.mark.parametrize("n_teams", [1, 3, 6])
def test_views_match_a_reference_built_from_the_state(n_teams):
    env = FormationEnv(
        num_envs=2, height=9, width=11, n_agents=12, n_landmarks=14, n_teams=n_teams,
        view_radius=2, max_steps=40, obstacle_density=0.1, history=True, seed=4,
    )  # fmt: skip
    td = env.reset()
    generator = torch.Generator().manual_seed(1)
    channels = env.n_obs_channels
    for _ in range(30):
        for team, group in enumerate(env.groups):
            assert torch.equal(
                td[group, "observation"][:, :, :channels], reference_views(env, td, team)
            )
            n = env.agent_counts[team]
            td.set((group, "action"), torch.randint(0, 5, (2, n), generator=generator))
        td = env.step(td)["next"]
    assert td["n_committed"].sum() > 0  # the check covered commits too


def memory_planes(td, agent: int = 0) -> tuple[list, list]:
    """(never-seen blocks, remembered free landmarks) of one agent, the last two planes."""
    view = td["team0", "observation"][0, agent]
    return view[-2].tolist(), view[-1].tolist()


def test_memory_planes_show_unseen_blocks_and_remembered_landmarks():
    # k = 1: 3x3 planes of 3x3-cell blocks; the centre block is the view, the right one the
    # cells 2-4 columns to the right; rows above and below are outside the grid (seen)
    env = make("A..L.....", memory=True)
    td = env.reset()
    assert memory_planes(td) == ([[0, 0, 0], [0, 0, 1], [0, 0, 0]], [[0] * 3] * 3)
    for _ in range(2):
        td = act(env, td, [RIGHT])
    unseen, marked = memory_planes(td)  # at column 2, the landmark (column 3) in view
    assert unseen == [[0, 0, 0], [0, 0, 1], [0, 0, 0]] and marked == [
        [0, 0, 0],
        [0, 1, 0],
        [0, 0, 0],
    ]
    for _ in range(2):
        td = act(env, td, [LEFT])
    assert td["team0", "observation"][0, 0, 2].sum() == 0  # out of view now...
    unseen, marked = memory_planes(td)  # ...but remembered, in the block to the right
    assert unseen == [[0, 0, 0], [0, 0, 1], [0, 0, 0]] and marked == [
        [0, 0, 0],
        [0, 0, 1],
        [0, 0, 0],
    ]
    td = act(env, env.reset(), [STAY])
    assert memory_planes(td) == ([[0, 0, 0], [0, 0, 1], [0, 0, 0]], [[0] * 3] * 3)  # a new episode


def test_memory_forgets_a_landmark_seen_taken():
    env = make("A..L..A", memory=True)
    td = env.reset()
    for agent_0, agent_1 in [(RIGHT, LEFT), (RIGHT, LEFT), (LEFT, LEFT), (LEFT, STAY)]:
        td = act(env, td, [agent_0, agent_1])  # agent 1 commits on the landmark
    assert td["team0", "committed"][0].tolist() == [False, True]
    assert memory_planes(td)[1][1] == [0, 0, 1]  # agent 0 has not seen it taken
    td = act(env, act(env, td, [RIGHT, STAY]), [RIGHT, STAY])
    assert memory_planes(td)[1] == [[0] * 3] * 3  # seen taken: forgotten
