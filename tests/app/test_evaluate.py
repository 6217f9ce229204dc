"""``phalanx evaluate`` and the episode summaries it shares with training."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from phalanx.cli import main
from phalanx.evaluation import evaluate_run, final_metrics, summarize


def test_evaluate_reproduces_the_final_training_evaluation(formation_run: Path) -> None:
    summary = json.loads((formation_run / "summary.json").read_text())
    assert evaluate_run(formation_run)["coverage"] == summary["eval"]["coverage"]


def test_evaluate_on_a_larger_grid_with_more_agents(formation_run: Path, capsys) -> None:
    overrides = ["env.height=12", "env.width=12", "env.n_landmarks=9", "env.max_steps=6"]
    assert main(["evaluate", str(formation_run), *overrides, "episodes=3"]) == 0
    fields = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert fields["episodes"] == 3
    assert 0.0 <= fields["coverage"] <= 1.0 and 1 <= fields["steps"] <= 6
    assert 1 <= len(fields["coverage_by_step"]) <= 6
    assert json.loads((formation_run / "eval.json").read_text()) == fields
    tagged = evaluate_run(formation_run, ["env.shape=x", "env.n_agents=5", "episodes=2", "tag=x"])
    assert json.loads((formation_run / "eval_x.json").read_text()) == tagged


def test_evaluate_writes_the_step_curve_and_on_request_the_visit_maps(
    formation_run: Path,
) -> None:
    fields = evaluate_run(formation_run, ["episodes=3", "heatmap=true", "tag=h"])
    saved = json.loads((formation_run / "eval_h.json").read_text())
    assert saved == fields and "visits" not in saved
    curve = fields["coverage_by_step"]
    assert 1 <= len(curve) <= 10 and curve == sorted(curve)  # coverage never drops
    assert math.isclose(curve[-1], fields["coverage"])  # every episode ended: final values
    with np.load(formation_run / "eval_h_visits.npz") as archive:
        assert archive.files == ["team0"]
        assert archive["team0"].shape == (8, 8)
        assert math.isclose(archive["team0"].sum(), 1.0)
    assert (formation_run / "eval_h_heatmap.png").stat().st_size > 0


def test_battle_visit_maps_have_one_density_per_team(battle_run: Path) -> None:
    fields = evaluate_run(battle_run, ["episodes=2", "heatmap=true", "opponent=scripted"])
    assert 1 <= len(fields["alive_by_step"]) <= 15
    with np.load(battle_run / "eval_visits.npz") as archive:
        assert archive.files == ["red", "blue"]
        assert all(math.isclose(archive[team].sum(), 1.0) for team in archive.files)
    assert (battle_run / "eval_heatmap.png").stat().st_size > 0


@pytest.mark.parametrize("opponent", ["random", "scripted", "self"])
def test_evaluate_battle_against_each_opponent(battle_run: Path, opponent: str) -> None:
    fields = evaluate_run(battle_run, [f"opponent={opponent}", "env.n_per_team=4", "episodes=2"])
    assert {"win_rate", "alive_ratio", "return", "steps"} <= set(fields)
    assert 0.0 <= fields["win_rate"] <= 1.0 and fields["alive_ratio"] >= 0.0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["evaluate", "/nonexistent/run"], "run directory '/nonexistent/run' does not exist"),
        (["evaluate"], "needs a run directory"),
    ],
)
def test_evaluate_bad_run_dir_is_one_sentence(args, message, capsys) -> None:
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err


def test_evaluate_dir_without_checkpoint(tmp_path: Path, capsys) -> None:
    assert main(["evaluate", str(tmp_path)]) == 2
    assert "has no checkpoint.pt" in capsys.readouterr().err


@pytest.mark.parametrize("override", ["env.heigth=3", "heatmap=maybe"])
def test_evaluate_bad_override(formation_run: Path, override: str, capsys) -> None:
    assert main(["evaluate", str(formation_run), override]) == 2
    assert override.split("=")[0].removeprefix("env.") in capsys.readouterr().err


def test_evaluate_refuses_other_position_features(formation_run: Path, capsys) -> None:
    assert main(["evaluate", str(formation_run), "env.position_features=false"]) == 2
    assert "env.position_features=False" in capsys.readouterr().err


def test_alive_ratio_and_win_at_episode_end() -> None:
    """phi = v / max(w, 1): 2 survivors against none -> 2; none on both sides -> 0."""
    td = TensorDict(
        {
            "n_alive_red": torch.tensor([2.0, 0.0, 1.0]),
            "n_alive_blue": torch.tensor([0.0, 0.0, 4.0]),
            "winner": torch.tensor([1.0, 0.0, 2.0]),
        },
        batch_size=[3],
    )
    metrics = final_metrics("battle", td, ["red", "blue"])
    assert metrics["alive_ratio"].tolist() == [2.0, 0.0, 0.25]
    assert metrics["win"].tolist() == [1.0, 0.0, 0.0]


def test_summarize_names_and_spreads() -> None:
    fields = summarize(
        {
            "team_return": torch.tensor([4.0, 8.0]),
            "steps": torch.tensor([10.0, 20.0]),
            "success": torch.tensor([1.0, 0.0]),
        },
        n_agents=4,
    )
    assert fields["return"] == 1.5 and fields["success_rate"] == 0.5
    assert fields["steps_std"] == 5.0 and fields["episodes"] == 2
