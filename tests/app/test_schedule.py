"""``opponent_schedule`` (one-command curricula), frozen opponents' sides, zero-shot at the end."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from phalanx.checkpoint import load_checkpoint
from phalanx.cli import main
from phalanx.config import compose, next_switch, training_opponent, validate
from phalanx.outputs import read_metrics

SCHEDULE = "opponent_schedule=[{from_frames:60,opponent:scripted}]"


def _comparable(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in row.items() if not k.startswith("perf/")} for row in rows]


def test_phases_pick_the_opponent_by_frames(tiny: dict) -> None:
    cfg = compose(
        [
            *tiny["battle"],
            "opponent_schedule=[{from_frames:60,opponent:self+scripted,opponent_mix:0.25},"
            "{from_frames:90,opponent:scripted}]",
        ]
    )
    assert training_opponent(cfg, 0) == ("self", 0.5)
    assert training_opponent(cfg, 60) == ("self+scripted", 0.25)
    assert training_opponent(cfg, 120) == ("scripted", 0.5)
    assert [next_switch(cfg, f) for f in (0, 60, 90)] == [60, 90, None]


@pytest.mark.parametrize(
    ("schedule", "message"),
    [
        ("[{from_frames:0,opponent:scripted}]", r"opponent_schedule\[0\].from_frames.*got 0"),
        (
            "[{from_frames:60,opponent:scripted},{from_frames:30,opponent:self}]",
            r"opponent_schedule\[1\].from_frames.*\(60\), got 30",
        ),
        ("[{from_frames:60,opponent:scripted,opponent_mix:2}]", r"opponent_mix.*got 2"),
    ],
)
def test_bad_schedules_are_one_clear_error(tiny: dict, schedule: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        validate(compose([*tiny["battle"], f"opponent_schedule={schedule}"]))


def test_one_command_schedule_equals_stop_and_resume(tmp_path: Path, tiny: dict) -> None:
    battle = tiny["battle"]
    scheduled, split = tmp_path / "scheduled", tmp_path / "split"
    summary = tiny["train"](scheduled, [*battle, SCHEDULE])
    assert summary["opponent_schedule"][0]["opponent"] == "scripted"
    tiny["train"](split, [*battle, "train.stop_after_iterations=2"])
    resumed = ["train", f"resume={split}", "opponent=scripted", "train.stop_after_iterations=null"]
    assert main(resumed) == 0
    rows = _comparable(read_metrics(scheduled / "metrics.csv"))
    assert len(rows) == 4 and "train/blue/td_loss" in rows[1]
    assert "train/blue/td_loss" not in rows[2] and "train/td_loss" in rows[3]
    assert rows == _comparable(read_metrics(split / "metrics.csv"))
    split_eval = json.loads((split / "summary.json").read_text())["eval"]
    assert summary["eval"] == split_eval


def test_resume_inside_a_later_phase_keeps_its_opponent(tmp_path: Path, tiny: dict) -> None:
    run_dir = tmp_path / "run"
    stopped = tiny["train"](run_dir, [*tiny["battle"], SCHEDULE, "train.stop_after_iterations=3"])
    assert stopped == {"stopped_at_iteration": 3, "frames": 90}
    assert main(["train", f"resume={run_dir}", "train.stop_after_iterations=null"]) == 0
    rows = read_metrics(run_dir / "metrics.csv")
    assert len(rows) == 4 and "train/td_loss" in rows[3]


def test_frozen_self_play_run_plays_its_own_second_team(
    tmp_path: Path, battle_run: Path, tiny: dict
) -> None:
    frozen_dir = tmp_path / "frozen"
    tiny["train"](frozen_dir, [*tiny["battle"], f"opponent={battle_run}", "train.total_frames=60"])
    source = load_checkpoint(battle_run)["learners"]
    frozen_blue = load_checkpoint(frozen_dir)["learners"]["blue"]["loss"]
    for name, value in source["blue"]["loss"].items():
        assert torch.equal(value, frozen_blue[name]), name
    assert any(
        not torch.equal(value, source["red"]["loss"][name]) for name, value in frozen_blue.items()
    )


def test_zero_shot_shapes_are_evaluated_and_tagged(tmp_path: Path, tiny: dict) -> None:
    run_dir = tmp_path / "run"
    overrides = [
        *tiny["formation"],
        "train.total_frames=40",
        "eval.zero_shot=[x,spiral:1]",
        "eval.zero_shot_episodes=2",
        "+eval.zero_shot_env={height:12,width:12,n_agents:null,n_landmarks:null,max_steps:6}",
    ]
    summary = tiny["train"](run_dir, overrides)
    assert set(summary["zero_shot"]) == {"x", "spiral:1"}
    for shape, tag in (("x", "x"), ("spiral:1", "spiral_1")):
        fields = json.loads((run_dir / f"eval_{tag}.json").read_text())
        assert fields["episodes"] == 2 and fields["steps"] <= 6
        assert summary["zero_shot"][shape]["coverage"] == fields["coverage"]
    assert json.loads((run_dir / "summary.json").read_text())["zero_shot"] == summary["zero_shot"]
