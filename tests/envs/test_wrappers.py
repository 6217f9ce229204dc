"""External env wrappers: specs, the Phalanx key contract, done/alive semantics, errors."""

import sys

import numpy as np
import pytest
import torch
from phalanx.envs import wrappers
from phalanx.envs.render import TEAM_COLORS, WALL_COLOR
from phalanx.envs.wrappers import (
    AgentIdFeatures,
    AliveFlag,
    make_magent2_battle,
    make_pettingzoo,
    make_vmas,
)
from tensordict import TensorDict
from torchrl.data import Categorical
from torchrl.envs.utils import check_env_specs

RPS = "pettingzoo.classic.rps_v2:parallel_env"


def hide_package(monkeypatch, package: str) -> None:
    """Make every ``import package...`` fail as if it were not installed."""
    names = [name for name in sys.modules if name == package or name.startswith(package + ".")]
    for name in {package, *names}:
        monkeypatch.setitem(sys.modules, name, None)


def assert_contract(env, td, group: str, n: int, batch: int = 2) -> None:
    """The keys and shapes the Phalanx learners read, on one step ``td`` of batch ``[B]``."""
    assert isinstance(env.full_action_spec[group, "action"], Categorical)
    assert td.get((group, "action")).shape == (batch, n)
    assert td.get((group, "action")).dtype == torch.int64
    following = td.get("next")
    assert following.get((group, "reward")).shape == (batch, n, 1)
    for key in ("done", "terminated", "truncated"):
        assert following.get((group, key)).shape == (batch, n, 1)
        assert following.get(key).shape == (batch, 1)
    alive = following.get((group, "alive"))
    assert alive.shape == (batch, n) and alive.dtype == torch.bool
    features = td.get((group, "features"))
    assert features.shape[:2] == (batch, n) and features.dtype == torch.float32


def test_alive_flag_reads_terminated_not_truncated():
    flag = AliveFlag(["red"], from_terminated=True)
    terminated = torch.tensor([[[True], [False], [False]]])
    next_td = TensorDict(
        {"red": TensorDict({"terminated": terminated}, batch_size=(1, 3))}, batch_size=(1,)
    )
    assert flag._call(next_td).get(("red", "alive")).tolist() == [[False, True, True]]


def test_alive_flag_from_own_hp_keeps_the_winners_survivors_alive_at_the_game_end():
    """MAgent2 terminates every agent when a team is wiped out; the survivors' own hp (the
    centre of their view's hp plane) still says who won. A removed agent's view is zeros."""
    flag = AliveFlag(["red"], from_terminated=True, hp_plane=2)
    view = torch.zeros(1, 3, 5, 3, 3)
    view[0, 0, 2, 1, 1] = 0.7  # a survivor
    view[0, 1, 2, 0, 0] = 1.0  # a neighbour's hp off the centre: this agent is dead
    terminated = torch.ones(1, 3, 1, dtype=torch.bool)  # the game ended: all terminated
    next_td = TensorDict(
        {"red": TensorDict({"terminated": terminated, "observation": view}, batch_size=(1, 3))},
        batch_size=(1,),
    )
    assert flag._call(next_td).get(("red", "alive")).tolist() == [[True, False, False]]


def test_agent_id_features_tell_agents_apart():
    features = AgentIdFeatures({"red": 3, "solo": 1})
    next_td = TensorDict(
        {
            "red": TensorDict({}, batch_size=(2, 3)),
            "solo": TensorDict({}, batch_size=(2, 1)),
        },
        batch_size=(2,),
    )
    out = features._call(next_td)
    assert out.get(("red", "features")).squeeze(-1).tolist() == [[0.0, 0.5, 1.0]] * 2
    assert out.get(("solo", "features")).tolist() == [[[0.0]]] * 2


# ----------------------------------------------------------------------------- MAgent2


@pytest.fixture(scope="module")
def magent2_env():
    pytest.importorskip("magent2")
    return make_magent2_battle(map_size=12, num_envs=2, max_cycles=4, seed=0)


def test_magent2_specs(magent2_env):
    check_env_specs(magent2_env, seed=None)


def test_magent2_groups_keys_and_shapes(magent2_env):
    assert magent2_env.group_map == {"red": ["red_0", "red_1"], "blue": ["blue_0", "blue_1"]}
    td = magent2_env.rollout(2)
    for group in ("red", "blue"):
        assert_contract(magent2_env, td[:, 0], group, n=2)
        observation = td.get((group, "observation"))
        assert observation.shape == (2, 2, 2, 5, 13, 13) and observation.dtype == torch.float32
        # channel-first: plane 1 (own team) is set at the centre of every agent's view
        assert (observation[..., 1, 6, 6] == 1).all()


def test_magent2_observation_is_the_permuted_pettingzoo_view():
    battle_v4 = pytest.importorskip("magent2.environments.battle_v4")
    env = make_magent2_battle(map_size=12, num_envs=1, max_cycles=4, seed=3)
    raw = battle_v4.parallel_env(map_size=12, max_cycles=4)
    raw.reset(seed=3)  # the wrapper seeds with a reset too
    raw_obs, _ = raw.reset()
    ours = env.reset().get(("blue", "observation"))[0, 1]
    torch.testing.assert_close(ours, torch.as_tensor(raw_obs["blue_1"]).permute(2, 0, 1))


def test_magent2_truncation_keeps_survivors_alive(magent2_env):
    td = magent2_env.rollout(10, break_when_any_done=True)
    assert td.shape[-1] == 4  # max_cycles
    last = td[:, -1].get("next")
    assert last.get("truncated").all() and last.get("done").all()
    assert not td[:, :-1].get(("next", "done")).any()
    for group in ("red", "blue"):
        # torchrl's mask drops everyone at the time limit; alive does not
        assert not last.get((group, "mask")).any()
        assert last.get((group, "alive")).all()


def test_magent2_seeded_rollouts_are_identical():
    pytest.importorskip("magent2")
    rollouts = []
    for _ in range(2):
        env = make_magent2_battle(map_size=12, num_envs=1, max_cycles=5, seed=7)
        torch.manual_seed(0)
        rollouts.append(env.rollout(3))
    torch.testing.assert_close(rollouts[0], rollouts[1])


def test_magent2_render_puts_red_west_of_blue(magent2_env):
    magent2_env.reset()
    frame = magent2_env.render(1)
    assert frame.shape == (480, 480, 3) and frame.dtype == np.uint8
    np.testing.assert_array_equal(frame[0, 0], WALL_COLOR)  # MAgent2's border wall
    red = np.argwhere((frame == TEAM_COLORS[0]).all(-1))
    blue = np.argwhere((frame == TEAM_COLORS[1]).all(-1))
    assert len(red) and len(blue)
    assert red[:, 1].mean() < blue[:, 1].mean()
    with pytest.raises(ValueError, match="env_index 2"):
        magent2_env.render(2)


def test_magent2_render_draws_a_wiped_out_team(magent2_env, monkeypatch):
    """MAgent2's own state() fails once a team has no agent left (the last frame of an
    episode won by elimination); the frame is drawn from the agents' positions instead."""
    magent2_env.reset()
    raw = magent2_env.base_env._envs[0]._env.unwrapped
    blue = raw._all_handles[1]
    get_pos, get_observation = raw.env.get_pos, raw.env.get_observation

    def no_blue_pos(handle):
        return np.zeros((0, 2), dtype=np.int32) if handle.value == blue.value else get_pos(handle)

    def no_blue_view(handle):
        view, features = get_observation(handle)
        return (view[:0], features[:0]) if handle.value == blue.value else (view, features)

    monkeypatch.setattr(raw.env, "get_pos", no_blue_pos)
    monkeypatch.setattr(raw.env, "get_observation", no_blue_view)
    with pytest.raises(ValueError):
        raw.state()
    frame = magent2_env.render(0)
    assert (frame == TEAM_COLORS[0]).all(-1).any()
    assert not (frame == TEAM_COLORS[1]).all(-1).any()


def test_magent2_bad_map_size():
    pytest.importorskip("magent2")
    with pytest.raises(ValueError, match="map_size must be >= 12"):
        make_magent2_battle(map_size=8)


def test_magent2_missing_package_names_the_extra(monkeypatch):
    hide_package(monkeypatch, "magent2")
    with pytest.raises(ImportError, match=r'pip install "phalanx\[magent2\]"'):
        make_magent2_battle(map_size=12)


# ----------------------------------------------------------------------------- VMAS


@pytest.fixture(scope="module")
def vmas_env():
    pytest.importorskip("vmas")
    return make_vmas(scenario="navigation", num_envs=2, max_steps=3, seed=0, n_agents=2)


def test_vmas_specs(vmas_env):
    check_env_specs(vmas_env, seed=None)


def test_vmas_groups_keys_and_shapes(vmas_env):
    assert vmas_env.group_map == {"agents": ["agent_0", "agent_1"]}
    td = vmas_env.rollout(2)
    assert_contract(vmas_env, td[:, 0], "agents", n=2)
    observation = td.get(("agents", "observation"))
    assert observation.shape[:3] == (2, 2, 2) and observation.dtype == torch.float32
    assert td.get(("next", "agents", "alive")).all()


def test_vmas_truncates_at_max_steps_for_every_agent(vmas_env):
    td = vmas_env.rollout(7, break_when_any_done=False)
    truncated = td.get(("next", "truncated")).squeeze(-1)
    expected = torch.tensor([False, False, True] * 2 + [False])
    assert (truncated == expected).all()
    per_agent = td.get(("next", "agents", "truncated")).squeeze(-1)
    assert (per_agent == truncated.unsqueeze(-1)).all()
    assert (td.get(("next", "agents", "done")).squeeze(-1) == per_agent).all()


def test_vmas_seeded_rollouts_are_identical():
    pytest.importorskip("vmas")
    rollouts = []
    for _ in range(2):
        env = make_vmas(scenario="navigation", num_envs=2, max_steps=5, seed=4, n_agents=2)
        torch.manual_seed(0)
        rollouts.append(env.rollout(3))
    torch.testing.assert_close(rollouts[0], rollouts[1])
    other = make_vmas(scenario="navigation", num_envs=2, max_steps=5, seed=5, n_agents=2)
    start = other.reset().get(("agents", "observation"))
    assert not torch.equal(start, rollouts[0][:, 0].get(("agents", "observation")))


def test_vmas_render(vmas_env):
    vmas_env.reset()
    frame = vmas_env.render(1)
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    assert frame.std() > 0


def test_vmas_unknown_scenario():
    pytest.importorskip("vmas")
    with pytest.raises(ValueError, match="unknown VMAS scenario 'nowhere'"):
        make_vmas(scenario="nowhere", num_envs=1)


def test_vmas_missing_package(monkeypatch):
    hide_package(monkeypatch, "vmas")
    with pytest.raises(ImportError, match="make_vmas needs the optional package 'vmas'"):
        make_vmas(scenario="navigation", num_envs=1)


# ----------------------------------------------------------------------------- PettingZoo


def test_pettingzoo_specs_and_contract():
    env = make_pettingzoo(env_path=RPS, num_envs=2, seed=0, max_cycles=3)
    check_env_specs(env, seed=None)
    assert env.group_map == {"player": ["player_0", "player_1"]}
    td = env.rollout(5)
    assert_contract(env, td[:, 0], "player", n=2)
    assert td.shape[-1] == 3  # rock-paper-scissors ends after max_cycles for both players


def test_batched_env_answers_attribute_queries_even_when_closed():
    # torchrl's SerialEnv recurses forever on hasattr() while its copies are not running
    env = make_pettingzoo(env_path=RPS, num_envs=2)
    assert not hasattr(env, "generator")
    env.close()
    assert not hasattr(env, "generator")


@pytest.mark.parametrize("channels_first", [True, None])
def test_pettingzoo_channels_first_on_a_magent2_env(channels_first):
    pytest.importorskip("magent2")
    env = make_pettingzoo(
        env_path="magent2.environments.battle_v4:parallel_env",
        map_size=12,
        channels_first=channels_first,
    )
    td = env.reset()
    assert td.get(("red", "observation")).shape == (1, 2, 5, 13, 13)
    assert td.get(("red", "alive")).all()


def test_pettingzoo_channels_first_refuses_vectors():
    with pytest.raises(ValueError, match="needs HxWxC observations; group 'player'"):
        make_pettingzoo(env_path=RPS, channels_first=True)


def test_pettingzoo_render_needs_rgb_array_mode():
    env = make_pettingzoo(env_path=RPS)  # rps_v2 takes **kwargs: no render_mode is added
    with pytest.raises(ValueError, match="render_mode='rgb_array'"):
        env.render(0)


@pytest.mark.parametrize(
    ("env_path", "error", "message"),
    [
        ("pettingzoo.classic.rps_v2", ValueError, "package.module:callable"),
        ("pettingzoo.classic.rps_v2:nothing", ValueError, "no callable 'nothing'"),
        ("pettingzoo.classic.rps_v2:env", ValueError, "not a PettingZoo ParallelEnv"),
        ("no_such_package.envs:make", ImportError, "pip install no_such_package"),
    ],
)
def test_pettingzoo_bad_env_path(env_path, error, message):
    with pytest.raises(error, match=message):
        make_pettingzoo(env_path=env_path)


@pytest.mark.parametrize("num_envs", [0, -1, 1.5])
def test_bad_num_envs(num_envs):
    with pytest.raises(ValueError, match="num_envs must be a positive integer"):
        wrappers.make_pettingzoo(env_path=RPS, num_envs=num_envs)


def test_pettingzoo_extra_starts_empty_and_takes_new_keys_from_the_command_line():
    """``env.extra={...}`` adds keyword arguments (the default env needs none: its own
    defaults), and ``channels_first=null`` is accepted as documented (decide per group)."""
    from phalanx.config import compose

    assert dict(compose(["env=pettingzoo"]).env.extra) == {}
    cfg = compose(
        ["env=pettingzoo", "env.extra={n_per_team: 3, height: 10}", "env.channels_first=null"]
    )
    assert dict(cfg.env.extra) == {"n_per_team": 3, "height": 10} and cfg.env.channels_first is None
    cfg = compose(["env=vmas", "+env.extra.shared_rew=false"])
    assert dict(cfg.env.extra) == {"shared_rew": False}


OUTSIDE_ENVS = {
    "mpe2": [
        "env.env_path=mpe2.simple_spread_v4:parallel_env",
        "env.extra={N: 2, max_cycles: 10}",
        "env.max_steps=10",
    ],
    "magent2": [
        "env.env_path=magent2.environments.adversarial_pursuit_v4:parallel_env",
        "env.channels_first=null",
        "env.extra={map_size: 10, max_cycles: 10}",
        "env.max_steps=10",
    ],
}


@pytest.mark.parametrize("package", sorted(OUTSIDE_ENVS))
def test_outside_pettingzoo_envs_train_through_phalanx_train(tmp_path, package):
    """Envs nobody here wrote, one with vector observations (MPE's simple spread) and one with
    images (MAgent2's adversarial pursuit, two groups), train and evaluate by the config."""
    pytest.importorskip(package)
    from phalanx.config import compose
    from phalanx.train import train

    overrides = [
        "env=pettingzoo",
        *OUTSIDE_ENVS[package],
        "algo=ddqn",
        "collector.num_envs=2",
        "train.total_frames=40",
        "algo.learning_starts=8",
        "algo.updates_per_batch=2",
        "algo.buffer.capacity=200",
        "algo.buffer.batch_size=8",
        "algo.hidden_sizes=[8]",
        "eval.every=1",
        "eval.episodes=2",
        "eval.final_episodes=2",
        "eval.gif=false",
        "train.progress=false",
        "threads=1",
    ]
    summary = train(compose(overrides), tmp_path)
    assert summary["frames"] == 40 and summary["eval"]["steps"] == 10.0
    assert np.isfinite(summary["eval"]["return"])
