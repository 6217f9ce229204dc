"""``phalanx report`` on a synthetic multirun: means and sample standard deviations."""

from __future__ import annotations

import json
import math
from pathlib import Path

from phalanx.cli import main
from phalanx.report import report


def _fake_run(path: Path, *, algo: str, seed: int, view: int, coverage: float) -> None:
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
    (path / "eval_x.json").write_text(json.dumps({"coverage": coverage / 2, "steps": 9.0}))


def test_report_means_and_std_over_seeds(tmp_path: Path, capsys) -> None:
    values = {
        ("mapf_dqn", 3): [0.5, 0.7, 0.9],
        ("mapf_dqn", 5): [0.8, 0.8, 0.8],
        ("random", 3): [0.1, 0.3, 0.2],
    }
    job = 0
    for (algo, view), coverages in values.items():
        for seed, coverage in enumerate(coverages):
            _fake_run(tmp_path / str(job), algo=algo, seed=seed, view=view, coverage=coverage)
            job += 1
    result = report(tmp_path)
    rows = {row["setting"]: row for row in result.rows}
    assert set(rows) == {
        "formation / mapf_dqn (env.view_radius=3)",
        "formation / mapf_dqn (env.view_radius=5)",
        "formation / random",
    }
    mean, std = rows["formation / mapf_dqn (env.view_radius=3)"]["coverage"]
    assert math.isclose(mean, 0.7) and math.isclose(std, 0.2)
    mean, std = rows["formation / random"]["coverage"]
    assert math.isclose(mean, 0.2) and math.isclose(std, 0.1)
    assert math.isclose(
        rows["formation / mapf_dqn (env.view_radius=5)"]["coverage"][1], 0.0, abs_tol=1e-12
    )
    assert rows["formation / random"]["seeds"] == 3
    assert "| formation / random | 3 | 100 | 11 ± 1 | 0.200 ± 0.100 |" in result.table
    zero_shot = rows["formation / random"]["x: coverage"]
    assert math.isclose(zero_shot[0], 0.1) and math.isclose(zero_shot[1], 0.05)
    assert "x: coverage" in result.table.splitlines()[0]
    assert (tmp_path / "report.md").read_text().strip() == result.table
    assert (tmp_path / "report.png").stat().st_size > 0
    exported = json.loads((tmp_path / "marl_eval.json").read_text())
    random_runs = exported["formation"]["default"]["random"]
    assert sorted(random_runs) == ["run_0", "run_1", "run_2"]
    assert random_runs["run_1"]["absolute_metrics"]["coverage"] == [0.3]
    assert random_runs["run_1"]["step_2"] == {"step_count": 30, "coverage": [0.3 * 3 / 3]}
    assert "env.view_radius=3" in exported["formation"]
    assert main(["report", str(tmp_path)]) == 0
    assert result.table in capsys.readouterr().out


def test_report_on_one_real_run(formation_run: Path) -> None:
    result = report(formation_run)
    assert len(result.rows) == 1 and result.rows[0]["seeds"] == 1
    assert "formation / mapf_dqn" in result.table


def test_report_without_runs_is_one_sentence(tmp_path: Path, capsys) -> None:
    assert main(["report", str(tmp_path)]) == 2
    assert "no run" in capsys.readouterr().err
