"""The centralized baseline: the tiled joint net (chunks of the trained team size), its learner
through ``phalanx train`` on tiny formation and battle envs, and zero-shot evaluation on more
(and fewer) agents than trained."""

import json

import pytest
import torch
from phalanx.modules import MultiAgentQNet, TiledJointQNet

from phalanx.algorithms import ALGOS, CentralizedConfig, TeamQLearner
from phalanx.config import compose
from phalanx.evaluation import evaluate_run
from phalanx.outputs import read_metrics
from phalanx.train import train

CHANNELS, SIDE, FEATURES, ACTIONS = 2, 3, 4, 5
DIMS = {"in_channels": CHANNELS, "view_size": SIDE, "n_features": FEATURES, "n_actions": ACTIONS}
COMMON = [
    "algo=centralized",
    "collector.num_envs=2",
    "eval.episodes=2",
    "eval.final_episodes=2",
    "eval.every=1",
    "eval.gif=false",
    "train.progress=false",
    "device=cpu",
    "threads=1",
    "algo.learning_starts=4",
    "algo.updates_per_batch=2",
    "algo.target_update_interval=2",
    "algo.buffer.capacity=500",
    "algo.buffer.batch_size=8",
    "algo.hidden_sizes=[16]",
    "algo.channels=[4]",
]
#: two iterations on a 7x7 grid with 3 agents; the evaluation env has 5 agents on 9x9.
FORMATION = [
    "env=formation",
    "env.height=7",
    "env.width=7",
    "env.n_landmarks=3",
    "env.view_radius=1",
    "env.max_steps=8",
    "train.total_frames=32",
    "+eval.env={height: 9, width: 9, n_landmarks: 5}",
    *COMMON,
]
BATTLE = [
    "env=battle",
    "env.height=8",
    "env.width=8",
    "env.n_per_team=2",
    "env.view_radius=1",
    "env.max_steps=8",
    "train.total_frames=32",
    *COMMON,
]


def tiled_net(n_agents=3):
    torch.manual_seed(0)
    return TiledJointQNet(n_agents=n_agents, trunk="cnn", hidden_sizes=(16,), channels=(4,), **DIMS)


def inputs(batch, n_agents):
    observation = torch.randint(0, 2, (batch, n_agents, CHANNELS, SIDE, SIDE), dtype=torch.uint8)
    return observation, torch.randn(batch, n_agents, FEATURES)


def test_tiled_net_is_the_joint_net_on_the_trained_team():
    net = tiled_net()
    joint = MultiAgentQNet(
        n_agents=3,
        share_params=True,
        centralized=True,
        trunk="cnn",
        hidden_sizes=(16,),
        channels=(4,),
        **DIMS,
    )
    joint.load_state_dict(net.state_dict())
    observation, features = inputs(2, 3)
    torch.testing.assert_close(net(observation, features), joint(observation, features))


def test_tiled_net_serves_larger_teams_in_chunks_of_the_trained_size():
    net = tiled_net()
    observation, features = inputs(2, 7)
    q_values = net(observation, features)
    assert q_values.shape == (2, 7, ACTIONS)
    for chunk in ([0, 1, 2], [3, 4, 5], [6, 0, 1]):
        expected = net(observation[:, chunk], features[:, chunk])
        agents = [agent for agent in chunk if agent >= chunk[0]]
        torch.testing.assert_close(q_values[:, agents], expected[:, : len(agents)])
    # one unbatched team
    torch.testing.assert_close(net(observation[0], features[0]), q_values[0])


def test_tiled_net_pads_a_smaller_team_by_wrapping_around():
    net = tiled_net(n_agents=4)
    observation, features = inputs(3, 2)
    padded = net(observation[:, [0, 1, 0, 1]], features[:, [0, 1, 0, 1]])
    torch.testing.assert_close(net(observation, features), padded[:, :2])


def test_tiled_net_fixes_the_joint_mode():
    with pytest.raises(ValueError, match="share_params"):
        TiledJointQNet(n_agents=2, share_params=False, **DIMS)


def test_centralized_config_is_a_joint_double_dqn_on_the_team_memory(make_corridor):
    config = ALGOS["centralized"]()
    assert isinstance(config, CentralizedConfig) and config.double_dqn
    learner = config.build(env=make_corridor(), group="team0")
    assert isinstance(learner, TeamQLearner)
    assert isinstance(learner.net, TiledJointQNet) and learner.net.centralized
    with pytest.raises(ValueError, match="mode must be one of"):
        CentralizedConfig(mode="shared").build(env=make_corridor(), group="team0")


@pytest.mark.parametrize("overrides", [FORMATION, BATTLE], ids=["formation", "battle"])
def test_centralized_trains_and_evaluates_on_other_team_sizes(tmp_path, overrides):
    summary = train(compose(overrides), tmp_path)
    rows = read_metrics(tmp_path / "metrics.csv")
    assert [row["iteration"] for row in rows] == [1, 2]
    # battle: self-play, both teams train (metrics per group)
    for prefix in ("train/",) if "env=formation" in overrides else ("train/red/", "train/blue/"):
        assert rows[-1][f"{prefix}updates"] == 4 and rows[-1][f"{prefix}td_loss"] >= 0
    assert summary["algo"] == "centralized" and summary["frames"] == 32
    if "env=formation" in overrides:
        # the periodic and final evaluations ran on 5 agents with the net trained on 3
        assert 0.0 <= summary["eval"]["coverage"] <= 1.0 and "eval/coverage" in rows[0]
        bigger = evaluate_run(
            tmp_path, ["env.n_landmarks=8", "env.height=10", "env.width=10", "episodes=2"]
        )
        smaller = evaluate_run(tmp_path, ["env.n_landmarks=2", "episodes=2", "tag=small"])
        for fields in (bigger, smaller):
            assert 0.0 <= fields["coverage"] <= 1.0 and 0 < fields["steps"] <= 8
        assert json.loads((tmp_path / "eval_small.json").read_text()) == smaller
    else:
        assert 0.0 <= summary["eval"]["win_rate"] <= 1.0
        fields = evaluate_run(tmp_path, ["env.n_per_team=5", "env.height=10", "episodes=2"])
        assert 0.0 <= fields["alive_ratio"] <= 1.0


def test_pooled_network_acts_for_any_team_size_and_reads_the_whole_team():
    from phalanx.modules import PooledTeamQNet

    net = PooledTeamQNet(
        n_agents=3, in_channels=2, view_size=3, n_features=4, n_actions=5, hidden_sizes=[8]
    )
    observation = torch.randint(0, 2, (2, 6, 2, 3, 3), dtype=torch.uint8)
    features = torch.randn(2, 6, 4)
    q_values = net(observation, features)
    assert q_values.shape == (2, 6, 5)
    moved = features.clone()
    moved[:, -1] += 1.0
    assert not torch.allclose(q_values[:, 0], net(observation, moved)[:, 0])
    with pytest.raises(ValueError, match="centralized network must be one of"):
        ALGOS["centralized"](network="tiled").build(env=None, group="team0")
