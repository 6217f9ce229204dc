"""BattleEnv: specs, every rule on a scripted layout, invariants, seeding, resets, errors."""

import itertools

import pytest
import torch
from phalanx.envs.battle import ACTION_DELTA, BattleEnv, BattleRewards
from phalanx.envs.grid import flat_index, local_views, resolve_moves, scatter_planes
from phalanx.envs.render import TEAM_COLORS
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

UP, DOWN, LEFT, RIGHT, TURN_LEFT, TURN_RIGHT, SHOOT = range(7)
F_UP, F_RIGHT, F_DOWN, F_LEFT = range(4)
STEP = -0.01


def make(layout: str, **kwargs) -> BattleEnv:
    kwargs.setdefault("view_radius", 2)
    return BattleEnv(num_envs=1, layout=layout, seed=0, **kwargs)


class Driver:
    """Steps a single-env layout with per-team action lists and keeps the last outputs."""

    def __init__(self, env: BattleEnv) -> None:
        self.env = env
        self.td = env.reset()

    def step(self, red: list[int], blue: list[int]) -> TensorDict:
        self.td["red", "action"] = torch.tensor([red])
        self.td["blue", "action"] = torch.tensor([blue])
        out = self.env.step(self.td)["next"]
        self.td = out.clone()
        return out

    def state(self) -> dict:
        return self.env.snapshot()


def rewards(out: TensorDict, group: str) -> list[float]:
    return out[group, "reward"].view(-1).tolist()


def test_check_env_specs_random_map_and_layout():
    check_env_specs(
        BattleEnv(
            num_envs=2,
            height=10,
            width=14,
            n_per_team=4,
            view_radius=2,
            seed=1,
            obstacle_density=0.1,
        )
    )
    check_env_specs(make("R.#\n..B"))


def test_spawns_inside_own_square_with_start_facing():
    env = BattleEnv(num_envs=3, height=12, width=20, n_per_team=6, view_radius=1, seed=3)
    env.reset()
    state = env.snapshot()
    red, blue = state["pos"][:, :6], state["pos"][:, 6:]
    assert (red[..., 1] < 10).all() and (blue[..., 1] >= 10).all()
    assert (state["facing"][:, :6] == F_RIGHT).all() and (state["facing"][:, 6:] == F_LEFT).all()
    assert (state["hp"] == 3).all() and state["alive"].all()
    flat = state["pos"][..., 0] * 20 + state["pos"][..., 1]
    assert all(len(set(row.tolist())) == 12 for row in flat)


def test_obstacles_stay_out_of_spawn_squares():
    env = BattleEnv(
        num_envs=2, height=12, width=20, n_per_team=4, view_radius=1, seed=0, obstacle_density=0.3
    )
    env.reset()
    walls = env.snapshot()["walls"]
    assert walls.float().mean() > 0.1
    areas = env._spawn_areas.any(0).view(12, 20)
    assert not (walls & areas).any()


def test_moves_and_start_occupied_cells_keep_facing():
    # red_0 moves down, red_1 right, red_2 down, red_3 left; blue_0 aims at the cell red_2
    # leaves, which was occupied at the start of the step, so it stays.
    driver = Driver(make("R#..\n....\nR.RB\n....\n...R"))
    out = driver.step([DOWN, RIGHT, DOWN, LEFT], [LEFT])
    assert driver.state()["pos"][0].tolist() == [[1, 0], [2, 1], [3, 2], [4, 2], [2, 3]]
    assert driver.state()["facing"][0].tolist() == [F_RIGHT] * 4 + [F_LEFT]
    assert rewards(out, "red") == pytest.approx([STEP] * 4)


def test_move_into_wall_or_border_fails():
    # red_0 into the wall, red_1 and blue_1 into the border; blue_0 up into a free cell.
    driver = Driver(make("R#\n.R\nBB"))
    driver.step([RIGHT, RIGHT], [UP, RIGHT])
    assert driver.state()["pos"][0].tolist() == [[0, 0], [1, 1], [1, 0], [2, 1]]


def test_contested_cell_has_exactly_one_winner():
    winners = set()
    for seed in range(8):
        env = BattleEnv(num_envs=1, layout="R.R\n...\n.B.", view_radius=1, seed=seed)
        driver = Driver(env)
        driver.step([RIGHT, LEFT], [UP])
        pos = driver.state()["pos"][0].tolist()
        at_centre = [p == [0, 1] for p in pos[:2]]
        assert sum(at_centre) == 1 and pos[2] == [1, 1]
        winners.add(at_centre.index(True))
    assert winners == {0, 1}


def test_turns_change_facing_clockwise():
    driver = Driver(make("R..\n...\n..B"))
    driver.step([TURN_LEFT], [TURN_RIGHT])
    assert driver.state()["facing"][0].tolist() == [F_UP, F_UP]
    driver.step([TURN_LEFT], [TURN_RIGHT])
    assert driver.state()["facing"][0].tolist() == [F_LEFT, F_RIGHT]
    driver.step([TURN_RIGHT], [TURN_RIGHT])
    assert driver.state()["facing"][0].tolist() == [F_UP, F_DOWN]


def test_shot_hits_only_the_cell_ahead():
    # Blue two cells ahead, and blue diagonally ahead: both missed.
    driver = Driver(make("R.B\n.B."))
    out = driver.step([SHOOT], [TURN_LEFT, TURN_LEFT])
    assert rewards(out, "red") == pytest.approx([2 * STEP])
    assert driver.state()["hp"][0].tolist() == [3, 3, 3]
    # Adjacent opponent ahead: hit.
    driver = Driver(make("RB."))
    out = driver.step([SHOOT], [RIGHT])
    assert rewards(out, "red") == pytest.approx([1 + STEP])
    assert rewards(out, "blue") == pytest.approx([-1 + STEP])
    assert driver.state()["hp"][0].tolist() == [3, 2]


def test_shot_ahead_follows_facing():
    # Red turns to face down, then hits the blue below it; the blue to its east is spared.
    driver = Driver(make("RB\nB."))
    driver.step([TURN_RIGHT], [TURN_LEFT, TURN_LEFT])
    driver.step([SHOOT], [TURN_LEFT, TURN_LEFT])
    assert driver.state()["hp"][0].tolist() == [3, 3, 2]


def test_no_friendly_fire():
    driver = Driver(make("RR.\n..B"))
    out = driver.step([SHOOT, TURN_LEFT], [TURN_LEFT])
    assert rewards(out, "red") == pytest.approx([2 * STEP, STEP])
    assert driver.state()["hp"][0].tolist() == [3, 3, 3]


def test_shooting_wall_border_or_empty_costs_attack_penalty():
    driver = Driver(make("R#.R\n...B\nR..."))
    out = driver.step([SHOOT, SHOOT, SHOOT], [TURN_LEFT])  # wall, border, empty
    assert rewards(out, "red") == pytest.approx([2 * STEP] * 3)


def test_two_shooters_on_one_target_both_count():
    # red_0 turns to face down onto blue; red_1, west of blue, already faces it.
    driver = Driver(make("...\n.R.\nRB."))
    driver.step([TURN_RIGHT, LEFT], [TURN_RIGHT])
    out = driver.step([SHOOT, SHOOT], [TURN_RIGHT])
    assert rewards(out, "red") == pytest.approx([1 + STEP, 1 + STEP])
    assert rewards(out, "blue") == pytest.approx([-2 + STEP])
    assert driver.state()["hp"][0].tolist() == [3, 3, 1]


def test_two_shooters_of_a_kill_both_get_the_kill_reward():
    driver = Driver(make("...\n.R.\nRB.", hp=2))
    driver.step([TURN_RIGHT, LEFT], [TURN_RIGHT])
    out = driver.step([SHOOT, SHOOT], [TURN_RIGHT])
    assert rewards(out, "red") == pytest.approx([1 + 5 + STEP, 1 + 5 + STEP])
    assert rewards(out, "blue") == pytest.approx([-2 - 5 + STEP])
    assert out["blue", "alive"].tolist() == [[False]]
    assert out["terminated"].item()


def test_mutual_shots_both_land():
    driver = Driver(make("RB"))
    out = driver.step([SHOOT], [SHOOT])
    assert rewards(out, "red") == pytest.approx([1 - 1 + STEP])
    assert rewards(out, "blue") == pytest.approx([1 - 1 + STEP])
    assert driver.state()["hp"][0].tolist() == [2, 2]


def test_shots_resolve_before_moves():
    driver = Driver(make("RB.\n..."))
    out = driver.step([SHOOT], [RIGHT])
    assert driver.state()["hp"][0].tolist() == [3, 2]
    assert driver.state()["pos"][0, 1].tolist() == [0, 2]
    assert rewards(out, "red") == pytest.approx([1 + STEP])


def test_three_hits_kill_terminate_and_red_wins():
    driver = Driver(make("RB"))
    for _ in range(2):
        out = driver.step([SHOOT], [UP])
        assert not out["done"].any()
        assert rewards(out, "blue") == pytest.approx([-1 + STEP])
    out = driver.step([SHOOT], [UP])
    assert rewards(out, "red") == pytest.approx([1 + 5 + STEP])
    assert rewards(out, "blue") == pytest.approx([-1 - 5 + STEP])
    assert out["terminated"].item() and not out["truncated"].item() and out["done"].item()
    assert out["winner"].item() == 1
    assert out["n_alive_red"].item() == 1 and out["n_alive_blue"].item() == 0
    assert out["blue", "terminated"].all() and out["red", "terminated"].all()


def test_blue_wins_when_red_is_wiped():
    driver = Driver(make("BR", hp=1))
    # Red faces east (away), blue faces west (away): both turn around first.
    driver.step([TURN_RIGHT], [TURN_RIGHT])
    driver.step([TURN_RIGHT], [TURN_RIGHT])
    out = driver.step([TURN_LEFT], [SHOOT])
    assert out["winner"].item() == 2 and out["terminated"].item()


def test_dead_agents_are_silent():
    driver = Driver(make("RB.\n..B\nR..", hp=1))
    out = driver.step([SHOOT, TURN_LEFT], [TURN_LEFT, TURN_LEFT])
    assert out["blue", "alive"].tolist() == [[False, True]]
    assert out["blue", "done"][0, :, 0].tolist() == [True, False] and not out["done"].any()
    for _ in range(3):
        # The dead blue_0 still faces red_0 (hp 1) and "shoots": nothing happens.
        out = driver.step([TURN_LEFT, UP], [SHOOT, TURN_LEFT])
        assert out["blue", "reward"][0, 0].item() == 0.0
        assert not out["blue", "observation"][0, 0].any()
        assert not out["blue", "features"][0, 0].any()
        assert out["red", "observation"][0, 0, 2, 2, 3].item() == 0  # corpse is invisible
    state = driver.state()
    assert state["alive"][0].tolist() == [True, True, False, True]
    assert state["pos"][0, 2].tolist() == [0, 1]


def test_dead_are_removed_before_moves():
    # red_1 steps into the cell of the blue that red_0 kills in the same step.
    driver = Driver(make("RB.\n.R.\n..B", hp=1))
    driver.step([SHOOT, UP], [TURN_LEFT, TURN_LEFT])
    assert driver.state()["pos"][0, 1].tolist() == [0, 1]


def test_truncation_at_max_steps_with_winner_by_count():
    driver = Driver(make("RB.\n..B", hp=1, max_steps=3))
    out = driver.step([SHOOT], [TURN_LEFT, TURN_LEFT])
    assert not out["done"].any() and out["winner"].item() == 0
    out = driver.step([TURN_LEFT], [TURN_LEFT, TURN_LEFT])
    assert not out["done"].any()
    out = driver.step([TURN_LEFT], [TURN_LEFT, TURN_LEFT])
    assert out["truncated"].item() and not out["terminated"].item()
    assert out["blue", "truncated"][0, :, 0].tolist() == [False, True]
    assert out["blue", "terminated"][0, :, 0].tolist() == [True, False]
    assert out["winner"].item() == 0  # 1 red vs 1 blue: a draw


def test_truncation_winner_has_more_living_agents():
    driver = Driver(make("RB.\nR.B\n...", hp=1, max_steps=2))
    driver.step([SHOOT, TURN_LEFT], [TURN_LEFT, TURN_LEFT])
    out = driver.step([TURN_LEFT, TURN_LEFT], [TURN_LEFT, TURN_LEFT])
    assert out["truncated"].item() and out["winner"].item() == 1


def reference_views(env: BattleEnv) -> torch.Tensor:
    """Views rebuilt plane by plane with grid.local_views, for comparison."""
    state = env.snapshot()
    batch, n = state["alive"].shape
    height, width = env.height, env.width
    present = state["alive"]
    blue = env._is_blue.long()
    walls = state["walls"].view(batch, 1, height, width).to(torch.uint8)
    team = scatter_planes(state["pos"], present, blue, 2, height, width)
    facing = scatter_planes(state["pos"], present, state["facing"], 4, height, width)
    wounded = scatter_planes(
        state["pos"], present & (state["hp"] < env.max_hp), torch.zeros_like(blue), 1, height, width
    )
    rest = torch.cat([wounded, facing], 1).view(batch, 5, height, width).to(torch.uint8)
    team = team.view(batch, 2, height, width).to(torch.uint8)
    outside = torch.tensor([1, 0, 0, 0, 0, 0, 0, 0])
    red_planes = torch.cat([walls, team[:, :1], team[:, 1:], rest], 1)
    blue_planes = torch.cat([walls, team[:, 1:], team[:, :1], rest], 1)
    red = local_views(red_planes, state["pos"][:, : env.n_red], env.view_radius, outside)
    blue_views = local_views(blue_planes, state["pos"][:, env.n_red :], env.view_radius, outside)
    views = torch.cat([red, blue_views], 1)
    return views * present.view(batch, n, 1, 1, 1).to(torch.uint8)


def test_observation_channels_on_a_layout():
    driver = Driver(make("#R.\n.BB\n...", view_radius=1))
    out = driver.step([SHOOT], [TURN_LEFT, RIGHT])
    red = out["red", "observation"][0, 0]  # red at (0, 1), centre of its 3x3 view
    assert red[0].tolist() == [[1, 1, 1], [1, 0, 0], [0, 0, 0]]  # border row and the wall
    assert red[1].tolist() == [[0, 0, 0], [0, 1, 0], [0, 0, 0]]  # itself
    assert red[2].tolist() == [[0, 0, 0], [0, 0, 0], [0, 1, 1]]  # the blues (blue_1 stayed)
    assert red[3].tolist() == [[0, 0, 0], [0, 0, 0], [0, 0, 0]]  # nobody wounded
    blue = out["blue", "observation"][0, 0]  # blue_0 at (1, 1) faces down after turning left
    assert blue[1].tolist() == [[0, 0, 0], [0, 1, 1], [0, 0, 0]]
    assert blue[2].tolist() == [[0, 1, 0], [0, 0, 0], [0, 0, 0]]
    assert blue[4 + F_DOWN].tolist() == [[0, 0, 0], [0, 1, 0], [0, 0, 0]]
    assert blue[4 + F_LEFT].tolist() == [[0, 0, 0], [0, 0, 1], [0, 0, 0]]
    assert blue[4 + F_RIGHT].tolist() == [[0, 1, 0], [0, 0, 0], [0, 0, 0]]
    features = out["blue", "features"][0]
    assert features[0, :4].tolist() == [0, 0, 1, 0]  # facing down
    assert features[:, 4].tolist() == [1, 1]  # hp fraction
    assert features[0, 5:12].tolist() == [0, 0, 0, 0, 1, 0, 0]  # last action: turn left
    assert features[:, 12].tolist() == [0, 1]  # agent id


def test_wounded_plane_and_hp_feature():
    driver = Driver(make("RB", view_radius=1))
    out = driver.step([SHOOT], [UP])
    assert out["red", "observation"][0, 0, 3].tolist() == [[0, 0, 0], [0, 0, 1], [0, 0, 0]]
    assert out["blue", "features"][0, 0, 4].item() == pytest.approx(2 / 3)


def check_moves_against_grid_kernel(start, end, action, alive, walls):
    """The env's moves follow grid.resolve_moves: the same agents move wherever a target cell
    has one contender, and the same number (0 or 1) move into each contested cell."""
    delta = ACTION_DELTA[action]
    movable = alive & (action < 4)
    batch, height, width = walls.shape
    _, reference = resolve_moves(start, delta, movable, walls.view(batch, -1), alive, height, width)
    moved = (end != start).any(-1)
    target = start + delta
    inside = ((target >= 0) & (target < torch.tensor([height, width]))).all(-1)
    target = torch.where(inside & movable, flat_index(target, width), height * width)
    contenders = torch.zeros(batch, height * width + 1, dtype=torch.long)
    contenders.scatter_add_(1, target, torch.ones_like(target))
    single = contenders.gather(1, target) == 1
    assert torch.equal(moved[single], reference[single])
    into_env = torch.zeros_like(contenders).scatter_add_(1, target, moved.long())[:, :-1]
    into_ref = torch.zeros_like(contenders).scatter_add_(1, target, reference.long())[:, :-1]
    assert (into_env <= 1).all() and torch.equal(into_env, into_ref)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_invariants_under_random_actions(seed):
    env = BattleEnv(
        num_envs=3,
        height=10,
        width=12,
        n_per_team=5,
        view_radius=2,
        seed=seed,
        obstacle_density=0.15,
        max_steps=10_000,
        hp=2,
    )
    td = env.reset()
    generator = torch.Generator().manual_seed(seed)
    previous = env.snapshot()
    # Agents alive at the start of a step: step cost + own shot (none, miss, hit, hit + kill)
    # - hits taken (up to 4 neighbours) + death.
    events = itertools.product((0, -0.01, 1, 6), range(5), (0, -5))
    allowed = torch.tensor([STEP + shot - taken + death for shot, taken, death in events])
    for _ in range(200):
        for group in ("red", "blue"):
            td[group, "action"] = torch.randint(0, 7, (3, 5), generator=generator)
        action = torch.cat([td["red", "action"], td["blue", "action"]], 1)
        out = env.step(td)["next"]
        state = env.snapshot()
        alive, pos = state["alive"], state["pos"]
        cells = pos[..., 0] * 12 + pos[..., 1]
        for env_index in range(3):
            living = cells[env_index][alive[env_index]]
            assert living.unique().numel() == living.numel()
            assert not state["walls"][env_index].view(-1)[living].any()
        assert not (alive & ~previous["alive"]).any()  # dead stay dead
        assert (state["hp"] <= previous["hp"]).all()
        assert ((pos - previous["pos"]).abs().sum(-1) <= 1).all()
        assert (pos[~alive] == previous["pos"][~alive]).all()
        reward = torch.cat([out["red", "reward"], out["blue", "reward"]], 1).view(3, -1)
        assert (reward[~previous["alive"]] == 0).all()
        live_rewards = reward[previous["alive"]]
        assert torch.isclose(live_rewards.unsqueeze(-1), allowed, atol=1e-5).any(-1).all()
        views = torch.cat([out["red", "observation"], out["blue", "observation"]], 1)
        assert torch.equal(views, reference_views(env))
        assert torch.equal(out["n_alive_red"], alive[:, :5].sum(1).float())
        check_moves_against_grid_kernel(previous["pos"], pos, action, alive, state["walls"])
        previous = state
        td = out.clone()
        if out["done"].any():
            break


def test_seeded_determinism():
    def rollout(seed: int) -> list[TensorDict]:
        env = BattleEnv(
            num_envs=2,
            height=10,
            width=12,
            n_per_team=4,
            view_radius=2,
            seed=seed,
            obstacle_density=0.1,
        )
        generator = torch.Generator().manual_seed(7)
        td = env.reset()
        outs = [td.clone()]
        for _ in range(30):
            for group in ("red", "blue"):
                td[group, "action"] = torch.randint(0, 7, (2, 4), generator=generator)
            td = env.step(td)["next"].clone()
            outs.append(td.clone())
        return outs

    first, second, other = rollout(5), rollout(5), rollout(6)
    assert all((a == b).all() for a, b in zip(first, second, strict=True))
    assert not all((a == b).all() for a, b in zip(first, other, strict=True))


def test_partial_reset_only_touches_flagged_envs():
    env = BattleEnv(num_envs=2, height=10, width=12, n_per_team=4, view_radius=2, seed=0)
    td = env.reset()
    start = env.snapshot()
    for _ in range(5):
        for group in ("red", "blue"):
            td[group, "action"] = torch.full((2, 4), RIGHT)
        td = env.step(td)["next"].clone()
    moved = env.snapshot()
    assert not torch.equal(moved["pos"][1], start["pos"][1])
    reset_td = td.clone()
    reset_td["_reset"] = torch.tensor([[False], [True]])
    out = env.reset(reset_td)
    after = env.snapshot()
    assert torch.equal(after["pos"][0], moved["pos"][0])
    assert (after["facing"][1] == torch.tensor([1] * 4 + [3] * 4)).all()
    assert env._steps.tolist() == [5, 0]
    assert torch.equal(out["red", "observation"][0], td["red", "observation"][0])


def test_collector_runs_through_episode_ends():
    from torchrl.collectors import Collector

    env = BattleEnv(
        num_envs=2, height=8, width=10, n_per_team=3, view_radius=1, seed=0, max_steps=6, hp=1
    )
    collector = Collector(env, policy=None, frames_per_batch=20, total_frames=40)
    batches = list(collector)
    collector.shutdown()
    assert len(batches) == 2 and batches[0].shape == (2, 10)
    data = torch.cat(batches, 1)
    steps = data["next", "done"].sum().item()
    assert steps >= 4  # every env ends an episode at least every 6 steps
    # After a done, the next step starts from a reset: everyone alive again.
    after_done = data["next", "done"][:, :-1, 0]
    assert data["red", "alive"][:, 1:][after_done].all()


def test_render_paints_agents():
    env = make("R..\n..B", view_radius=1)
    env.reset()
    frame = env.render(cell=8)
    assert frame.shape == (16, 24, 3) and frame.dtype.name == "uint8"
    red_centre = frame[4, 4].astype(float)
    assert abs(red_centre - TEAM_COLORS[0]).max() < 40


def test_custom_reward_table():
    env = make("RB", rewards=BattleRewards(step=0.0, attack_hit=2.0, attacked=-3.0))
    out = Driver(env).step([SHOOT], [UP])
    assert rewards(out, "red") == pytest.approx([2.0])
    assert rewards(out, "blue") == pytest.approx([-3.0])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"layout": "R.X\n..B"}, "'X'"),
        ({"layout": "R..\n..."}, "'B'"),
        ({"layout": "R..\n.B"}, "equal length"),
        ({"height": 10, "width": 10, "n_per_team": 30}, "n_per_team=30"),
        ({"height": 0, "width": 10, "n_per_team": 3}, "height"),
        ({"height": 10, "width": 10, "n_per_team": None}, "n_per_team"),
        ({"height": 10, "width": 10, "n_per_team": 3, "obstacle_density": 1.5}, "1.5"),
        ({"height": 10, "width": 10, "n_per_team": 3, "max_steps": 0}, "max_steps"),
        ({"height": 10, "width": 10, "n_per_team": 3, "hp": 0}, "hp"),
        ({"layout": "RB", "obstacle_density": 0.2}, "0.2"),
    ],
)
def test_bad_input_raises_value_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        BattleEnv(num_envs=1, view_radius=1, **kwargs)
