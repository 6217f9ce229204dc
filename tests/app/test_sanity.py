"""Every learner learns: a smoke version of ``bench/sanity.py`` on a 5x5 formation with 2
agents and 2 landmarks (12 steps, 6,000 frames, the ``sanity`` preset's values). It fails when
a learner's final coverage is not clearly above the random policy's on the same evaluation
episodes, as when a sign, a target or a gradient path breaks (seconds per learner)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from phalanx.config import compose
from phalanx.train import train

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
from sanity import LEARNERS  # noqa: E402  (the bench's list of learners)

SMOKE = [
    "experiment=sanity",
    "env.height=5",
    "env.width=5",
    "env.max_steps=12",
    "train.total_frames=6048",
    "eval.every=1000",
    # the last networks: the smoke fails when learning breaks, not chosen among evaluations
    "eval.select=last",
    "eval.final_episodes=32",
    "train.progress=false",
    "threads=1",
    "device=cpu",
]
#: the smoke's 6,000 frames are too few for the sanity preset's slower rates of the joint
#: networks (1e-4: ctdt 0.20 here, random's coverage; centralized 0.66) and of MADDPG's critic
#: (3e-4: 0.31); at 1e-3 they cover 0.80-0.91.
PER_ALGO = {
    "centralized": ["algo.lr=0.001"],
    "ctdt": ["algo.lr=0.001"],
    "maddpg": ["algo.critic_lr=0.001"],
}
#: coverage above random's that every learner reaches here (they reach 0.59-0.77 above it).
MARGIN = 0.2


def smoke_coverage(algo: str, run_dir) -> float:
    overrides = [*SMOKE, f"algo={algo}", *PER_ALGO.get(algo, [])]
    return float(train(compose(overrides), run_dir)["eval"]["coverage"])


@pytest.fixture(scope="module")
def random_coverage(tmp_path_factory) -> float:
    return smoke_coverage("random", tmp_path_factory.mktemp("random"))


@pytest.mark.parametrize("algo", LEARNERS)
def test_every_learner_beats_random_on_a_tiny_formation(algo, tmp_path, random_coverage):
    coverage = smoke_coverage(algo, tmp_path)
    assert random_coverage < 0.3
    assert coverage >= random_coverage + MARGIN, (
        f"{algo} covers {coverage:.3f}, random {random_coverage:.3f}: it no longer learns."
    )
