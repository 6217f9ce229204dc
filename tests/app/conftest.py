"""Tiny configurations shared by the application tests (seconds per run on one CPU thread)."""

from __future__ import annotations

from pathlib import Path

import pytest

from phalanx.config import compose
from phalanx.train import train

COMMON = [
    "collector.num_envs=2",
    "eval.episodes=2",
    "eval.final_episodes=2",
    "train.progress=false",
    "device=cpu",
    "threads=1",
]
LEARNER = [
    "algo.learning_starts=8",
    "algo.updates_per_batch=2",
    "algo.target_update_interval=4",
    "algo.buffer.capacity=2000",
    "algo.buffer.batch_size=8",
    "algo.hidden_sizes=[16]",
]
#: formation, MAPF-DQN: 8x8 grid, 4 landmarks and agents, episodes of 10 steps, 4 iterations.
FORMATION = [
    "env=formation",
    "algo=mapf_dqn",
    "env.height=8",
    "env.width=8",
    "env.n_landmarks=4",
    "env.view_radius=1",
    "env.max_steps=10",
    "train.total_frames=80",
    "eval.every=2",
    *COMMON,
    *LEARNER,
]
#: battle, Double DQN self-play: 10x10 grid, 3 per team, episodes of 15 steps, 4 iterations.
BATTLE = [
    "env=battle",
    "algo=ddqn",
    "env.height=10",
    "env.width=10",
    "env.n_per_team=3",
    "env.view_radius=1",
    "env.max_steps=15",
    "train.total_frames=120",
    "eval.every=2",
    *COMMON,
    *LEARNER,
]


def tiny_train(run_dir: Path, overrides: list[str]) -> dict:
    """Train a tiny config into ``run_dir``; returns the summary."""
    return train(compose(overrides), run_dir)


@pytest.fixture(scope="session")
def tiny() -> dict:
    """The tiny override lists and the training helper, for the test modules."""
    return {"formation": list(FORMATION), "battle": list(BATTLE), "train": tiny_train}


@pytest.fixture(scope="session")
def formation_run(tmp_path_factory) -> Path:
    run_dir = tmp_path_factory.mktemp("formation") / "run"
    tiny_train(run_dir, FORMATION)
    return run_dir


@pytest.fixture(scope="session")
def battle_run(tmp_path_factory) -> Path:
    run_dir = tmp_path_factory.mktemp("battle") / "run"
    tiny_train(run_dir, BATTLE)
    return run_dir
