"""Collection in worker processes (``collector.num_workers``): the workers' batches make up
the same ``[B, T]`` batch, and after ``update_policy_weights_()`` they act with the learner's
current exploration rate and networks."""

from __future__ import annotations

import functools

import pytest
from phalanx.collectors import make_collector
from phalanx.envs.configs import FormationConfig

from phalanx.algorithms import ALGOS

ENV = FormationConfig(height=7, width=7, n_landmarks=3, view_radius=1, max_steps=5)


@pytest.mark.parametrize("backend", ["local", "ray"])
def test_two_workers_collect_one_batch_with_the_learners_exploration_rate(backend: str) -> None:
    """``ray``: the same on a Ray instance started for the test (skipped without Ray)."""
    if backend == "ray":
        ray = pytest.importorskip("ray")
    env = ENV.build(num_envs=4, device="cpu", seed=0)
    algo = ALGOS["ddqn"]()
    algo.hidden_sizes = [8]
    learner = algo.build(env=env, group="team0")
    explore, greedy = learner.policy(explore=True), learner.policy(explore=False)
    workers = [functools.partial(ENV.build, num_envs=2, device="cpu", seed=s) for s in (1, 2)]
    collector = make_collector(
        env=env,
        policy=explore,
        frames_per_batch=20,
        total_frames=60,
        workers=workers,
        backend=backend,
    )
    try:
        batches = iter(collector)
        explore[-1].eps.fill_(1.0)
        collector.update_policy_weights_()
        uniform = next(batches)
        assert uniform.batch_size == (4, 5)
        explore[-1].eps.fill_(0.0)  # what a learner's update does as epsilon anneals
        collector.update_policy_weights_()
        chosen = next(batches)
    finally:
        collector.shutdown()
        if backend == "ray":
            ray.shutdown()

    def agree(batch):
        replay = greedy(batch.exclude(("team0", "action")).clone())
        return (replay["team0", "action"] == batch["team0", "action"]).float().mean()

    assert agree(chosen) == 1.0  # the workers act greedily once told epsilon is 0
    assert agree(uniform) < 0.5  # uniform actions agree with the greedy ones about 1/5 of the time
