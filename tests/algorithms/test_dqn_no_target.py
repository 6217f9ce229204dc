"""``dqn_no_target``: its loss has no target network, so its TD target moves with every step."""

import torch
from phalanx.collectors import make_collector

from phalanx.algorithms import ALGOS
from phalanx.config import compose


def _filled(name, env):
    config = ALGOS[name](hidden_sizes=[8], learning_starts=1, lr=1e-2, updates_per_batch=1)
    learner = config.build(env=env, group="team0", seed=0)
    collector = make_collector(
        env=env, policy=learner.policy(explore=True), frames_per_batch=64, total_frames=64
    )
    for batch in collector:
        learner.extend(batch)
    collector.shutdown()
    return learner


def test_it_bootstraps_from_the_online_network(corridor_env):
    learner = _filled("dqn_no_target", corridor_env)
    assert learner.target_updater is None and not learner.loss.delay_value
    before = [p.clone() for p in learner.net.parameters()]
    metrics = learner.update(frames_seen=64)
    assert metrics["train/updates"] == 1.0 and torch.isfinite(
        torch.tensor(metrics["train/td_loss"])
    )
    assert any(not torch.equal(a, b) for a, b in zip(before, learner.net.parameters(), strict=True))
    learner.load_state_dict(learner.state_dict())


def test_dqn_keeps_its_target_network(corridor_env):
    learner = _filled("dqn", corridor_env)
    assert learner.target_updater is not None and learner.loss.delay_value


def test_it_composes_with_the_quick_preset_as_a_member_of_the_dqn_family():
    cfg = compose(["env=battle", "algo=dqn_no_target"])
    assert (cfg.algo.learning_starts, cfg.algo.updates_per_batch) == (2000, 20)
