"""FormationEnv and BattleEnv as PettingZoo ParallelEnvs: API checker, agents leaving, spaces."""

import warnings

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test
from phalanx.envs.battle import BattleEnv
from phalanx.envs.formation import FormationEnv
from phalanx.envs.pettingzoo_api import (
    GridParallelEnv,
    battle_parallel_env,
    formation_parallel_env,
    to_parallel_env,
)
from phalanx.envs.wrappers import make_pettingzoo
from torchrl.envs.utils import check_env_specs

FORMATION = {"height": 8, "width": 8, "n_agents": 6, "n_teams": 2, "view_radius": 2}
BATTLE = {"height": 10, "width": 10, "n_per_team": 3, "view_radius": 2}
STAY, LEFT = 0, 3
DOWN, SHOOT = 1, 6


def make_envs():
    return [
        formation_parallel_env(**FORMATION, max_steps=30, seed=0, render_mode="rgb_array"),
        battle_parallel_env(**BATTLE, max_steps=30, seed=0, render_mode="rgb_array"),
    ]


@pytest.mark.parametrize("index", [0, 1], ids=["formation", "battle"])
def test_parallel_api_test_passes_without_warnings(index):
    env = make_envs()[index]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parallel_api_test(env, num_cycles=40)
    assert [str(warning.message) for warning in caught] == []


@pytest.mark.parametrize("index", [0, 1], ids=["formation", "battle"])
def test_observations_lie_in_their_spaces(index):
    env = make_envs()[index]
    observations, _ = env.reset(seed=3)
    for _ in range(3):
        for agent, observation in observations.items():
            assert env.observation_space(agent).contains(observation), agent
        actions = {agent: env.action_space(agent).sample() for agent in env.agents}
        observations, *_ = env.step(actions)


def test_agent_names_and_spaces_follow_the_groups():
    formation, battle = make_envs()
    assert formation.possible_agents == [f"team{t}_{i}" for t in range(2) for i in range(3)]
    assert battle.possible_agents == [f"{g}_{i}" for g in ("red", "blue") for i in range(3)]
    space = battle.observation_space("blue_2")
    assert space["observation"].shape == (8, 5, 5) and space["observation"].dtype == np.uint8
    assert space["features"].shape == (13,) and space["features"].dtype == np.float32
    assert battle.action_space("red_0").n == 7
    assert formation.action_space("team1_0").n == 5


def test_committed_agent_leaves_and_the_rest_truncate():
    layout = "LA.L\n.A.."
    env = formation_parallel_env(layout=layout, view_radius=1, max_steps=3)
    env.reset()
    env.step({"team0_0": LEFT, "team0_1": STAY})
    _, rewards, terminations, truncations, _ = env.step({"team0_0": STAY, "team0_1": STAY})
    assert rewards["team0_0"] == pytest.approx(10.0)
    assert terminations == {"team0_0": True, "team0_1": False}
    assert env.agents == ["team0_1"]
    observations, rewards, terminations, truncations, _ = env.step({"team0_1": STAY})
    assert set(observations) == {"team0_1"}  # only the agents that acted report
    assert truncations == {"team0_1": True} and terminations == {"team0_1": False}
    assert env.agents == []


def test_dead_agent_leaves_and_termination_ends_everyone():
    env = battle_parallel_env(layout="RB", view_radius=1, max_steps=20)
    env.reset()
    for _ in range(2):
        _, rewards, terminations, _, _ = env.step({"red_0": SHOOT, "blue_0": DOWN})
        assert not any(terminations.values())
    assert rewards["blue_0"] < 0 < rewards["red_0"]
    _, rewards, terminations, truncations, _ = env.step({"red_0": SHOOT, "blue_0": DOWN})
    assert terminations == {"red_0": True, "blue_0": True}
    assert truncations == {"red_0": False, "blue_0": False}
    assert rewards["red_0"] > 5 and rewards["blue_0"] < -5
    assert env.agents == []


def test_reset_with_seed_is_reproducible():
    env = formation_parallel_env(**FORMATION, max_steps=10)
    first, _ = env.reset(seed=11)
    second, _ = env.reset(seed=11)
    for agent in env.possible_agents:
        np.testing.assert_array_equal(first[agent]["observation"], second[agent]["observation"])
        np.testing.assert_array_equal(first[agent]["features"], second[agent]["features"])


def test_render_returns_the_env_frame():
    formation, battle = make_envs()
    for env in (formation, battle):
        env.reset(seed=0)
        frame = env.render()
        assert frame.dtype == np.uint8 and frame.ndim == 3
        np.testing.assert_array_equal(frame, env.env.render(0))
    silent = formation_parallel_env(**FORMATION, max_steps=10)
    silent.reset()
    with pytest.warns(UserWarning, match="render_mode='rgb_array'"):
        assert silent.render() is None


def test_to_parallel_env_accepts_a_factory():
    env = to_parallel_env(lambda: BattleEnv(num_envs=1, **BATTLE, max_steps=5))
    assert isinstance(env, GridParallelEnv)
    assert len(env.reset()[0]) == 6


def test_bad_arguments_are_value_errors():
    with pytest.raises(ValueError, match="num_envs=1"):
        to_parallel_env(FormationEnv(num_envs=2, **FORMATION, max_steps=5))
    with pytest.raises(ValueError, match="num_envs=3"):
        battle_parallel_env(**BATTLE, max_steps=5, num_envs=3)
    with pytest.raises(ValueError, match="'human'"):
        battle_parallel_env(**BATTLE, max_steps=5, render_mode="human")
    with pytest.raises(ValueError, match="reset"):
        battle_parallel_env(**BATTLE, max_steps=5).step({})
    env = battle_parallel_env(**BATTLE, max_steps=5)
    with pytest.raises(ValueError, match="unknown agent 'green_0'"):
        env.observation_space("green_0")
    env.reset()
    with pytest.raises(ValueError, match="action 7 of 'red_1'"):
        env.step({"red_1": 7})


def test_step_after_the_episode_is_a_value_error():
    env = formation_parallel_env(layout="LA", view_radius=1, max_steps=1)
    env.reset()
    env.step({"team0_0": STAY})
    assert env.agents == []
    with pytest.raises(ValueError, match="episode is over"):
        env.step({})


def test_round_trip_through_make_pettingzoo_gives_the_phalanx_keys():
    env = make_pettingzoo(
        env_path="phalanx.envs.pettingzoo_api:battle_parallel_env",
        num_envs=2,
        channels_first=None,  # views are C x S x S already: left alone
        **BATTLE,
        max_steps=4,
        seed=0,
    )
    check_env_specs(env, seed=None)
    td = env.reset()
    np.testing.assert_array_equal(env.render(1), env.base_env._envs[1]._env.env.render(0))
    assert td.get(("red", "observation")).shape == (2, 3, 8, 5, 5)
    assert td.get(("blue", "features")).shape == (2, 3, 13)
    assert td.get(("blue", "alive")).all()


def test_make_pettingzoo_refuses_to_permute_channel_first_views():
    with pytest.raises(ValueError, match="channel-first already"):
        make_pettingzoo(
            env_path="phalanx.envs.pettingzoo_api:battle_parallel_env",
            channels_first=True,
            **BATTLE,
            max_steps=4,
        )
