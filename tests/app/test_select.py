"""``eval.select=best``: the run is judged by the networks of its best periodic evaluation."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import pytest
import torch

from phalanx.checkpoint import load_best, load_checkpoint, selected_checkpoint
from phalanx.cli import main
from phalanx.outputs import read_metrics
from phalanx.train import keep_best

SELECT = ["eval.select=best", "eval.every=1", "train.total_frames=120"]


@pytest.fixture(scope="module")
def selected_runs(tmp_path_factory, tiny: dict) -> dict[str, Path]:
    """The same tiny formation run judged by its last and by its best networks."""
    root = tmp_path_factory.mktemp("select")
    runs = {"best": root / "best", "last": root / "last"}
    tiny["train"](runs["best"], [*tiny["formation"], *SELECT])
    tiny["train"](runs["last"], [*tiny["formation"], *SELECT[1:]])
    return runs


def _train_rows(run_dir: Path) -> list[dict]:
    rows = read_metrics(run_dir / "metrics.csv")
    return [{k: v for k, v in row.items() if k.startswith("train/")} for row in rows]


def test_selection_leaves_training_alone(selected_runs: dict[str, Path]) -> None:
    assert _train_rows(selected_runs["best"]) == _train_rows(selected_runs["last"])
    assert not (selected_runs["last"] / "best.pt").exists()
    assert "selected" not in json.loads((selected_runs["last"] / "summary.json").read_text())


def test_the_best_validation_evaluation_is_kept(selected_runs: dict[str, Path]) -> None:
    run_dir = selected_runs["best"]
    rows = read_metrics(run_dir / "metrics.csv")
    scores = [row["eval/coverage"] for row in rows]
    # ties go to the later evaluation
    chosen = max(range(len(scores)), key=lambda index: (scores[index], index))
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["selected"] == {
        "metric": "coverage",
        "value": scores[chosen],
        "iteration": rows[chosen]["iteration"],
        "frames": rows[chosen]["frames"],
    }
    best = load_best(run_dir)
    assert best["iteration"] == rows[chosen]["iteration"] and set(best["learners"]) == {"team0"}
    assert "buffer" not in best["learners"]["team0"]
    last = load_checkpoint(run_dir)  # the resume point keeps the last networks and the replay
    assert last["iteration"] == len(rows) and "buffer" in last["learners"]["team0"]
    judged = selected_checkpoint(run_dir)["learners"]["team0"]["loss"]
    for name, value in best["learners"]["team0"]["loss"].items():
        assert torch.equal(judged[name], value), name


def test_periodic_evaluations_play_validation_episodes(selected_runs: dict[str, Path]) -> None:
    # the last iteration's networks are the same in both runs; only the episodes differ
    best_rows = read_metrics(selected_runs["best"] / "metrics.csv")
    last_rows = read_metrics(selected_runs["last"] / "metrics.csv")
    validation = [row["eval/return"] for row in best_rows]
    final_seeds = [row["eval/return"] for row in last_rows]
    assert validation != final_seeds


def test_evaluate_uses_the_selected_networks(selected_runs: dict[str, Path], capsys) -> None:
    run_dir = selected_runs["best"]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert main(["evaluate", str(run_dir)]) == 0
    assert json.loads(capsys.readouterr().out.splitlines()[-1])["coverage"] == pytest.approx(
        summary["eval"]["coverage"]
    )
    # eval.select=last judges the last networks: those of the run that never selected
    assert main(["evaluate", str(run_dir), "eval.select=last"]) == 0
    last = json.loads(capsys.readouterr().out.splitlines()[-1])
    reference = json.loads((selected_runs["last"] / "summary.json").read_text())["eval"]
    assert last["coverage"] == pytest.approx(reference["coverage"])
    assert last["return"] == pytest.approx(reference["return"])


def test_a_resumed_run_selects_as_the_whole_one(
    selected_runs: dict[str, Path], tmp_path: Path, tiny: dict
) -> None:
    split = tmp_path / "split"
    tiny["train"](split, [*tiny["formation"], *SELECT, "train.stop_after_iterations=3"])
    assert main(["train", f"resume={split}", "train.stop_after_iterations=null"]) == 0
    whole = json.loads((selected_runs["best"] / "summary.json").read_text())
    resumed = json.loads((split / "summary.json").read_text())
    assert resumed["selected"] == whole["selected"] and resumed["eval"] == whole["eval"]


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["eval.select=worst"], "eval.select must be one of ('last', 'best'), got 'worst'."),
        (
            ["eval.select=best", "eval.select_by=min"],
            "eval.select_by must be one of ('pooled', 'worst'), got 'min'.",
        ),
        (["eval.select_by=worst"], "it needs eval.select=best, got 'last'."),
        (
            ["eval.select=best", "eval.select_by=worst"],
            "eval.select_by=worst needs a two-team evaluation against a mix of bots "
            "(eval.opponent=scripted+random), got the opponent 'self'.",
        ),
        (["eval.select=best", "eval.every=0"], "eval.select=best needs periodic evaluations"),
        (
            ["eval.select=best", "eval.validation_seed_offset=10000"],
            "eval.validation_seed_offset=10000 equals eval.seed_offset",
        ),
    ],
)
def test_bad_selections_stop_with_one_sentence(
    tmp_path: Path, tiny: dict, capsys, overrides: list[str], message: str
) -> None:
    code = main(["train", *tiny["formation"], *overrides, f"hydra.run.dir={tmp_path / 'run'}"])
    assert code == 2
    assert message in capsys.readouterr().err


class _Learner:
    def state_dict(self, replay: bool = True) -> dict:
        return {"replay": replay}


def _selecting_run(tmp_path: Path, select_by: str) -> SimpleNamespace:
    cfg = SimpleNamespace(eval=SimpleNamespace(select_by=select_by))
    return SimpleNamespace(
        cfg=cfg,
        selected=None,
        iteration=0,
        frames=0,
        learners={"red": _Learner()},
        trained=["red"],
        run_dir=tmp_path,
    )


@pytest.mark.parametrize(("select_by", "iteration"), [("pooled", 1), ("worst", 2)])
def test_worst_selection_keeps_the_team_that_beats_both_bots(
    tmp_path: Path, select_by: str, iteration: int
) -> None:
    # evaluation 1 beats random and loses to scripted; evaluation 2 wins less but against both
    evaluations = [
        {"eval/win_rate": 0.75, "eval/win_rate_vs_scripted": 0.5, "eval/win_rate_vs_random": 1.0},
        {"eval/win_rate": 0.7, "eval/win_rate_vs_scripted": 0.65, "eval/win_rate_vs_random": 0.75},
        {"eval/win_rate": 0.5, "eval/win_rate_vs_scripted": 0.0, "eval/win_rate_vs_random": 1.0},
    ]
    run = _selecting_run(tmp_path, select_by)
    for index, scores in enumerate(evaluations, start=1):
        run.iteration, run.frames = index, 10 * index
        keep_best(run, scores)
    assert run.selected["iteration"] == iteration
    expected = {"pooled": ("win_rate", 0.75), "worst": ("worst_win_rate", 0.65)}[select_by]
    assert (run.selected["metric"], run.selected["value"]) == expected
    assert load_best(tmp_path)["iteration"] == iteration
