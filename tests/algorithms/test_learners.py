"""Every ALGOS entry builds, acts, stores, updates and resumes exactly; a DQN learns."""

import dataclasses
import io
import math

import pytest
import torch
from phalanx.collectors import make_collector
from phalanx.envs.battle import BattleEnv
from phalanx.envs.formation import FormationEnv
from tensordict.nn import TensorDictSequential
from torchrl.envs.utils import ExplorationType, set_exploration_type

from phalanx.algorithms import ALGOS, GroupLearner

TINY = {"hidden_sizes": [8], "channels": [4], "learning_starts": 1, "target_update_interval": 2}


def tiny_config(name):
    config = ALGOS[name]()
    if dataclasses.is_dataclass(config) and hasattr(config, "buffer"):
        config = dataclasses.replace(config, **TINY)
        config.buffer = dataclasses.replace(config.buffer, capacity=256, batch_size=8)
        config.exploration = dataclasses.replace(config.exploration, anneal_frames=64)
    return config


def tiny_envs(make_corridor):
    return {
        "corridor": lambda: make_corridor(num_envs=2, n_agents=2, seed=0),
        "formation": lambda: FormationEnv(
            num_envs=2, height=6, width=6, n_agents=3, view_radius=1, max_steps=6, seed=0
        ),
        "battle": lambda: BattleEnv(
            num_envs=2, height=6, width=6, n_per_team=2, view_radius=1, max_steps=6, seed=0
        ),
    }


def run_iterations(learners, env, iterations, frames=8, start=0):
    policy = TensorDictSequential(*[learner.policy(explore=True) for learner in learners.values()])
    collector = make_collector(
        env=env, policy=policy, frames_per_batch=frames, total_frames=frames * iterations
    )
    metrics = []
    for index, batch in enumerate(collector):
        for learner in learners.values():
            learner.extend(batch)
            metrics.append(learner.update(start + (index + 1) * frames))
    collector.shutdown()
    return metrics


def build(config, env, seed):
    return {
        group: config.build(env=env, group=group, seed=seed + index)
        for index, group in enumerate(env.group_map)
    }


def q_outputs(learners, td):
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        out = td.clone()
        for learner in learners.values():
            out = learner.policy(explore=False)(out)
    return out


STATEFUL = {"recurrent": True, "sequence_length": 2, "burn_in": 1}


@pytest.mark.parametrize(
    "env_name,name,options",
    [
        *[(env, name, {}) for env in ("corridor", "formation", "battle") for name in sorted(ALGOS)],
        # the GRU whose state lasts the episode, sequence replay: shared and per-agent nets
        ("formation", "ddqn", STATEFUL),
        ("formation", "mapf_dqn", STATEFUL),
        ("formation", "dqn_no_target", STATEFUL),
        ("battle", "dueling_ddqn", STATEFUL),
        # n-step returns: shared, per-agent and joint nets, MADDPG's critic
        ("formation", "ddqn", {"n_step": 3}),
        ("formation", "mapf_dqn", {"n_step": 3}),
        ("formation", "centralized", {"n_step": 3}),
        ("formation", "ctdt", {"n_step": 3}),
        ("battle", "maddpg", {"n_step": 3}),
    ],
)
def test_algo_trains_and_resumes_exactly(name, env_name, options, make_corridor):
    make_env = tiny_envs(make_corridor)[env_name]
    env = make_env()
    config = dataclasses.replace(tiny_config(name), **options)
    if not config.supports_env(env):
        pytest.skip(f"{name} does not support the {env_name} env")
    learners = build(config, env, seed=0)
    assert all(isinstance(learner, GroupLearner) for learner in learners.values())
    metrics = run_iterations(learners, env, iterations=2)
    trains = next(iter(learners.values())).trains
    if trains:
        assert "train/td_loss" in metrics[-1] and metrics[-1]["train/updates"] == 2
        assert 0.0 <= metrics[-1]["train/epsilon"] <= 1.0
    blob = io.BytesIO()
    torch.save({group: learner.state_dict() for group, learner in learners.items()}, blob)
    blob.seek(0)
    states = torch.load(blob, weights_only=False)
    resumed = build(config, make_env(), seed=7)
    for group, learner in resumed.items():
        learner.load_state_dict(states[group])
    probe = make_env().reset()
    torch.manual_seed(5)
    expected = q_outputs(learners, probe)
    torch.manual_seed(5)
    got = q_outputs(resumed, probe)
    for group in learners:
        assert torch.equal(expected[group, "action"], got[group, "action"])
        if trains:
            torch.testing.assert_close(expected[group, "action_value"], got[group, "action_value"])
    if trains:
        batch_env = make_env()
        torch.manual_seed(11)
        after = run_iterations(learners, batch_env, iterations=1, start=16)
        torch.manual_seed(11)
        resumed_after = run_iterations(resumed, make_env(), iterations=1, start=16)
        assert after == resumed_after


def greedy_return(learner, env, steps):
    td = env.reset()
    total = 0.0
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        for _ in range(steps):
            td = learner.policy(explore=False)(td)
            td = env.step(td)
            total += float(td["next", "team0", "reward"].sum())
            td = td["next"].clone()
    return total / env.num_envs


@pytest.mark.parametrize("n_step", [1, 3])
def test_ddqn_beats_random_on_the_corridor(n_step, make_corridor):
    torch.manual_seed(0)
    env = make_corridor(num_envs=8, n_agents=1, length=5, max_steps=10, seed=0)
    config = ALGOS["ddqn"](
        hidden_sizes=[32],
        lr=3e-3,
        gamma=0.9,
        n_step=n_step,
        target_update_interval=25,
        updates_per_batch=4,
        learning_starts=64,
    )
    config.buffer = dataclasses.replace(config.buffer, capacity=5000, batch_size=32)
    config.exploration = dataclasses.replace(
        config.exploration, kind="linear", values=[1.0, 0.05], anneal_frames=1500
    )
    learner = config.build(env=env, group="team0", seed=0)
    random_learner = ALGOS["random"]().build(env=env, group="team0")
    collector = make_collector(
        env=env, policy=learner.policy(explore=True), frames_per_batch=32, total_frames=2400
    )
    for index, batch in enumerate(collector):
        learner.extend(batch)
        learner.update((index + 1) * 32)
    collector.shutdown()
    assert learner.n_updates >= 250
    test_env = make_corridor(num_envs=16, n_agents=1, length=5, max_steps=10, seed=123)
    learned = greedy_return(learner, test_env, 10)
    random_env = make_corridor(num_envs=16, n_agents=1, length=5, max_steps=10, seed=123)
    floor = greedy_return(random_learner, random_env, 10)
    # the best return is +10 minus a few step costs; random commits rarely
    assert learned > 9.0 and learned > floor + 3.0


def test_stateful_learner_replays_the_state_the_collector_carried(make_corridor):
    """Through a collector the GRU state travels with the env (primer, ``is_init``): a stored
    sequence that starts an episode starts from zeros, a later one from the carried state."""
    env = tiny_envs(make_corridor)["formation"]()
    config = dataclasses.replace(tiny_config("mapf_dqn"), **STATEFUL)
    learners = build(config, env, seed=0)
    run_iterations(learners, env, iterations=1)
    stored = learners["team0"].buffer[:]
    starts = stored["is_init"][:, 0]
    assert bool(starts.any()) and bool((~starts).any())
    assert not stored["rnn_state"][starts].any()
    assert stored["rnn_state"][~starts].abs().sum(-1).gt(0).all()
    assert learners["team0"].agent_samples_per_update == 8 * 3 * (2 - 1)


@pytest.mark.parametrize(
    "options,match",
    [
        ({"sequence_length": 2}, "positive with recurrent=true"),
        ({"recurrent": True, "sequence_length": -1}, "sequence_length must be 0"),
        ({"recurrent": True, "sequence_length": 2, "burn_in": 2}, r"burn_in must be in \[0, "),
    ],
)
def test_sequence_options_are_checked(options, match, make_corridor):
    env = tiny_envs(make_corridor)["formation"]()
    config = dataclasses.replace(tiny_config("ddqn"), **options)
    with pytest.raises(ValueError, match=match):
        config.build(env=env, group="team0")


def test_mapf_dqn_can_test_every_agent_on_the_mean_network():
    env = FormationEnv(
        num_envs=2, height=6, width=6, n_agents=3, view_radius=1, max_steps=6, seed=0
    )
    learner = tiny_config("mapf_dqn").build(env=env, group="team0", seed=0)
    with torch.no_grad():
        for value in learner.net.params.values(True, True):
            value.add_(torch.randn_like(value))  # the agents' networks differ
    td = env.reset()
    own = q_outputs({"team0": learner}, td).get(("team0", "action_value"))
    mean = tiny_config("mapf_dqn")
    mean.test_network = "mean"
    mean_learner = mean.build(env=env, group="team0", seed=0)
    mean_learner.net.load_state_dict(learner.net.state_dict())
    tested = q_outputs({"team0": mean_learner}, td).get(("team0", "action_value"))
    explore = mean_learner.policy(explore=True)
    with torch.no_grad():
        trained = explore(td.clone()).get(("team0", "action_value"))
    torch.testing.assert_close(trained, own)  # training acts with each agent's own network
    single = learner.net.get_stateful_net()
    weights = learner.net.params.data.apply(lambda p: p.mean(0), batch_size=[])
    with torch.no_grad(), weights.to_module(single):
        expected = single(td.get(("team0", "observation")).float(), td.get(("team0", "features")))
    torch.testing.assert_close(tested, expected)
    assert not torch.allclose(tested, own)


@pytest.mark.parametrize("consensus", [0.0, 0.5, 1.0])
def test_mapf_dqn_consensus_moves_each_network_toward_the_mean(consensus):
    env = FormationEnv(
        num_envs=2, height=6, width=6, n_agents=3, view_radius=1, max_steps=6, seed=0
    )
    config = dataclasses.replace(tiny_config("mapf_dqn"), consensus=consensus)
    learner = config.build(env=env, group="team0", seed=0)
    params = learner.net.params
    with torch.no_grad():
        for value in params.values(True, True):
            value.add_(torch.randn_like(value))
    before = params.detach().clone()
    mean = before.apply(lambda p: p.mean(0, keepdim=True).expand_as(p))
    learner.target_updater.step()  # torchrl counts interval + 1 steps: the first only counts
    torch.testing.assert_close(params.detach(), before)
    learner.target_updater.step()
    expected = before.apply(lambda p, m: p + consensus * (m - p), mean)
    torch.testing.assert_close(params.detach(), expected)
    target = learner.loss.target_value_network_params
    for value in target.values(True, True):
        torch.testing.assert_close(value, value[:1].expand_as(value))


@pytest.mark.parametrize(
    "options,match",
    [
        ({"test_network": "average"}, "test_network must be one of"),
        ({"consensus": 1.5}, r"consensus must be in \[0, 1\]"),
        ({"test_network": "mean", **STATEFUL}, "test_network=mean averages"),
    ],
)
def test_mapf_dqn_test_network_is_checked(options, match, make_corridor):
    env = tiny_envs(make_corridor)["formation"]()
    config = dataclasses.replace(tiny_config("mapf_dqn"), **options)
    with pytest.raises(ValueError, match=match):
        config.build(env=env, group="team0")


def test_a_sequence_memory_needs_whole_sequences_per_batch(make_corridor):
    env = tiny_envs(make_corridor)["formation"]()
    config = dataclasses.replace(tiny_config("ddqn"), recurrent=True, sequence_length=4)
    learner = config.build(env=env, group="team0")
    learner.check_batch(8)
    with pytest.raises(ValueError, match="sequence_length=4 must divide the collector's 6 steps"):
        learner.check_batch(6)


@pytest.mark.parametrize(
    "name,key",
    [
        ("mapf_dqn", "steps_to_next_obs"),
        ("centralized", ("team0", "steps_to_next_obs")),
        ("maddpg", ("team0", "steps_to_next_obs")),
    ],
)
def test_n_step_memory_holds_the_window_lengths_the_loss_discounts_by(name, key, make_corridor):
    env = tiny_envs(make_corridor)["formation"]()
    config = dataclasses.replace(tiny_config(name), n_step=3)
    learners = build(config, env, seed=0)
    run_iterations(learners, env, iterations=1)
    learner = learners["team0"]
    steps = learner.buffer[:][key]
    assert steps.min() >= 1 and steps.max() == 3 and bool(steps.lt(3).any())
    assert learner.loss.value_estimator.tensor_keys.steps_to_next_obs == key


@pytest.mark.parametrize("name", ["ddqn", "mapf_dqn"])
def test_sequence_replay_takes_n_step_windows_inside_each_sequence(name, make_corridor):
    env = tiny_envs(make_corridor)["formation"]()
    config = dataclasses.replace(tiny_config(name), n_step=3, **STATEFUL)
    learners = build(config, env, seed=0)
    metrics = run_iterations(learners, env, iterations=2)
    learner = learners["team0"]
    steps = learner.buffer[:]["steps_to_next_obs"]  # [M, L, 1]; L = 2 cuts the windows
    assert steps.shape[1:] == (2, 1) and steps[:, 1].eq(1).all() and bool(steps[:, 0].eq(2).any())
    assert learner.loss.value_estimator.tensor_keys.steps_to_next_obs == "steps_to_next_obs"
    assert [m["train/updates"] for m in metrics] == [1.0, 2.0]
    assert all(math.isfinite(m["train/td_loss"]) for m in metrics)


@pytest.mark.parametrize(
    "name,options,match",
    [
        ("ddqn", {"n_step": 0}, "n_step must be a positive integer, got 0"),
        ("maddpg", {"n_step": 1.5}, "maddpg n_step must be a positive integer, got 1.5"),
        ("maddpg", {"n_step": 2, **STATEFUL}, "n_step > 1 needs one-step replay"),
    ],
)
def test_n_step_options_are_checked(name, options, match, make_corridor):
    env = tiny_envs(make_corridor)["formation"]()
    config = dataclasses.replace(tiny_config(name), **options)
    with pytest.raises(ValueError, match=match):
        config.build(env=env, group="team0")
