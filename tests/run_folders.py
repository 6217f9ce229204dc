"""Run folders as ``phalanx train`` + ``phalanx evaluate ... tag=x`` leave them, for the tests
of what reads them (``phalanx report``, ``bench/figures.py``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def write_run(
    path: Path,
    *,
    algo: str,
    seed: int,
    view: int,
    coverage: float,
    curve: list[float] | None = None,
    visits: np.ndarray | None = None,
) -> None:
    """A run folder as ``phalanx train`` + ``phalanx evaluate ... tag=x`` leave it; ``curve``
    is the tagged evaluation's ``coverage_by_step``, ``visits`` its ``team0`` visit map."""
    path.mkdir(parents=True)
    config = f"env_name: formation\nalgo_name: {algo}\nseed: {seed}\nenv:\n  view_radius: {view}\n"
    (path / "config.yaml").write_text(config)
    summary = {
        "env": "formation",
        "algo": algo,
        "seed": seed,
        "frames": 100,
        "wall_time_s": 10.0 + seed,
        "eval": {"coverage": coverage, "return": 2 * coverage, "steps": 50.0},
    }
    (path / "summary.json").write_text(json.dumps(summary))
    rows = "iteration,frames,eval/coverage\n" + "".join(
        f"{i},{10 * i},{coverage * i / 3}\n" for i in range(1, 4)
    )
    (path / "metrics.csv").write_text(rows)
    tagged = {"coverage": coverage / 2, "steps": 9.0}
    if curve is not None:
        tagged["coverage_by_step"] = curve
    (path / "eval_x.json").write_text(json.dumps(tagged))
    if visits is not None:
        np.savez(path / "eval_x_visits.npz", team0=visits)
