"""The scripted battle bot: each rule on a layout, batching, errors, and it beats random."""

import pytest
import torch
from phalanx.envs.battle import BattleEnv
from phalanx.modules.scripted import ScriptedBattlePolicy

UP, DOWN, LEFT, RIGHT, TURN_LEFT, TURN_RIGHT, SHOOT = range(7)


def actions(layout: str, group: str = "red", view_radius: int = 3) -> list[int]:
    env = BattleEnv(num_envs=1, layout=layout, view_radius=view_radius, seed=0)
    td = ScriptedBattlePolicy(group=group)(env.reset())
    return td[group, "action"][0].tolist()


def test_shoots_opponent_ahead():
    assert actions("RB") == [SHOOT]
    assert actions("RB", group="blue") == [SHOOT]


def test_turns_toward_adjacent_opponent():
    assert actions("B.\nR.") == [TURN_LEFT]  # red faces east, opponent above
    assert actions("R.\nB.") == [TURN_RIGHT]  # opponent below
    assert actions("BR") == [TURN_RIGHT]  # opponent behind: turn (right) first


def test_steps_toward_distant_opponent_it_faces():
    assert actions("R..B") == [RIGHT]


def test_turns_toward_main_direction_of_distant_opponent():
    assert actions("...B\n....\n....\nR...") == [RIGHT]  # tie: horizontal first, faced
    assert actions(".B..\n....\n....\nR...") == [TURN_LEFT]  # mostly north


def test_diagonal_opponent_steps_sideways_to_get_it_ahead():
    assert actions(".B\nR.") == [UP]


def test_nearest_opponent_is_chosen():
    # One opponent far east (straight ahead), one right above: turn toward the close one.
    assert actions("B.....\nR....B") == [TURN_LEFT]
    # Diagonal neighbour (distance 2) beats the one ahead at distance 3.
    assert actions(".B..\nR..B") == [UP]


def test_explores_toward_enemy_side_and_sidesteps_walls():
    assert actions("R........\n.........\n........B", view_radius=1) == [RIGHT]
    assert actions(".........\n....B....\n........R", group="blue", view_radius=1) == [LEFT]
    assert actions("B........\n.........\n........R", group="blue", view_radius=1)[0] in (UP, DOWN)
    # Not facing the enemy side (red facing up or west): turn toward east first.
    empty = torch.zeros(2, 8, 3, 3, dtype=torch.uint8)
    bot = ScriptedBattlePolicy(group="red")
    assert bot.act(empty, torch.tensor([0, 3])).tolist() == [TURN_RIGHT, TURN_RIGHT]
    assert bot.act(empty, torch.tensor([2, 1])).tolist() == [TURN_LEFT, RIGHT]
    assert actions("........B\n.R#......\nR........", view_radius=1)[0] in (UP, DOWN)


def test_batched_over_envs_and_agents():
    env = BattleEnv(num_envs=3, height=10, width=14, n_per_team=4, view_radius=2, seed=0)
    td = env.reset()
    for group in ("red", "blue"):
        ScriptedBattlePolicy(group=group)(td)
        action = td[group, "action"]
        assert action.shape == (3, 4) and action.dtype == torch.int64
        assert ((action >= 0) & (action < 7)).all()


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match="'green'"):
        ScriptedBattlePolicy(group="green")
    with pytest.raises(ValueError, match="'north'"):
        ScriptedBattlePolicy(group="red", enemy_side="north")
    with pytest.raises(ValueError, match="side 1"):
        ScriptedBattlePolicy(group="red").act(torch.zeros(2, 8, 1, 1), torch.zeros(2).long())


def win_rate(scripted_red: bool, episodes: int = 10, seed: int = 0) -> float:
    """Share of episodes red wins against blue, red scripted or random, blue random."""
    n, steps = 6, 120
    env = BattleEnv(
        num_envs=episodes,
        height=14,
        width=20,
        n_per_team=n,
        view_radius=3,
        seed=seed,
        max_steps=steps,
    )
    red = ScriptedBattlePolicy(group="red")
    generator = torch.Generator().manual_seed(seed)
    td = env.reset()
    winner = torch.zeros(episodes)
    ended = torch.zeros(episodes, dtype=torch.bool)
    for _ in range(steps):
        if scripted_red:
            red(td)
        else:
            td["red", "action"] = torch.randint(0, 7, (episodes, n), generator=generator)
        td["blue", "action"] = torch.randint(0, 7, (episodes, n), generator=generator)
        td = env.step(td)["next"].clone()
        new = td["done"].view(-1) & ~ended
        winner[new] = td["winner"][new]
        ended |= new
        if ended.all():
            break
    return (winner == 1).float().mean().item()


def test_scripted_beats_random():
    scripted, random = win_rate(True), win_rate(False)
    assert scripted >= 0.8
    assert scripted >= random + 0.5
