"""The replay ratio every learner logs (``train/replay_ratio``): agent transitions drawn per
agent transition collected, counting a team transition as its agents' transitions, so methods
with agent and team memories compare on one scale."""

from __future__ import annotations

import pytest
from phalanx.envs.formation import FormationEnv

from phalanx.algorithms import ALGOS

AGENTS, BATCH, UPDATES = 3, 8, 2


@pytest.mark.parametrize(
    "algo_name,agent_samples",
    [
        ("ddqn", BATCH),  # one shared network: a minibatch of agent transitions
        ("mapf_dqn", BATCH * AGENTS),  # one minibatch per agent's network
        ("centralized", BATCH * AGENTS),  # team transitions
        ("maddpg", BATCH * AGENTS),
    ],
)
def test_replay_ratio_counts_agent_transitions_drawn_per_collected(algo_name, agent_samples):
    env = FormationEnv(
        num_envs=2, height=8, width=8, n_landmarks=AGENTS, view_radius=1, max_steps=6
    )
    algo = ALGOS[algo_name]()
    algo.hidden_sizes = [8]
    algo.buffer.batch_size, algo.learning_starts, algo.updates_per_batch = BATCH, 1, UPDATES
    learner = algo.build(env=env, group="team0")
    learner.extend(env.rollout(6, learner.policy(explore=True), break_when_any_done=False))
    metrics = learner.update(frames_seen=12)
    assert learner.agent_samples_per_update == agent_samples
    assert metrics["train/updates"] == UPDATES
    assert metrics["train/replay_ratio"] == pytest.approx(UPDATES * agent_samples / (12 * AGENTS))
