"""Faults lose no finished work and stop with one sentence: NaN, corrupt checkpoints, a taken
run directory, Ctrl-C, a full disk, a failing optional output, a bot that cannot play the
evaluation."""

from __future__ import annotations

import errno
import json
import os
import signal
from pathlib import Path
from types import SimpleNamespace

import pytest

import phalanx.checkpoint
from phalanx import train as train_module
from phalanx.checkpoint import load_checkpoint
from phalanx.cli import EXIT_FAULT, main
from phalanx.config import compose, validate
from phalanx.train import EXIT_INTERRUPTED, TrainingDiverged, resume

FAST = ["eval.zero_shot=[]", "eval.gif=false", "train.checkpoint_every=1"]


def test_a_diverging_learner_stops_and_keeps_the_last_good_checkpoint(tmp_path, tiny):
    run_dir = tmp_path / "run"
    with pytest.raises(TrainingDiverged, match=r"non-finite at iteration \d+ .*train/td_loss"):
        tiny["train"](
            run_dir, [*tiny["formation"], *FAST, "algo.lr=1e30", "algo.learning_starts=100"]
        )
    checkpoint = load_checkpoint(run_dir)
    assert 0 < checkpoint["frames"] < 80 and not (run_dir / "summary.json").exists()


def test_non_finite_reward_parameters_are_refused_up_front():
    with pytest.raises(ValueError, match="env.rewards.kill must be a finite number, got nan"):
        validate(compose(["env=battle", "env.rewards.kill=nan"]))
    with pytest.raises(ValueError, match="env.team_reward must be a finite number"):
        validate(compose(["env=formation", "env.team_reward=inf"]))


@pytest.mark.parametrize("content", [b"", b"not a checkpoint at all", b"PK\x03\x04truncated"])
def test_a_corrupt_checkpoint_is_one_sentence_and_exit_2(tmp_path, capsys, content):
    (tmp_path / "checkpoint.pt").write_bytes(content)
    with pytest.raises(ValueError, match="is not a readable checkpoint"):
        load_checkpoint(tmp_path)
    assert main(["evaluate", str(tmp_path)]) == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith("phalanx evaluate: error:") and "\n" not in error


def test_a_failed_set_up_leaves_no_run_directory_and_one_sentence(tmp_path, tiny, capsys):
    """An opponent checkpoint that cannot be read fails inside the set-up (after Hydra made the
    run directory): the message names the file, with no chained detail, and no directory stays."""
    opponent = tmp_path / "opponent"
    opponent.mkdir()
    (opponent / "checkpoint.pt").write_bytes(b"junk")
    run_dir = tmp_path / "run"
    argv = [*tiny["battle"], f"opponent={opponent}", f"hydra.run.dir={run_dir}"]
    with pytest.raises(SystemExit) as stopped:  # inside hydra.main: the exit code is raised
        main(["train", *argv])
    assert stopped.value.code == 2
    error = capsys.readouterr().err.strip()
    assert error.endswith("it may be truncated or come from elsewhere.") and "\n" not in error
    assert not run_dir.exists()
    with pytest.raises(ValueError, match="not a readable checkpoint"):
        tiny["train"](run_dir, [*tiny["battle"], f"opponent={opponent}"])
    assert not run_dir.exists()  # the Python API makes the directory once everything is built


def test_a_finished_run_is_not_overwritten(tmp_path, tiny):
    run_dir = tmp_path / "run"
    tiny["train"](run_dir, [*tiny["formation"], *FAST])
    rows = (run_dir / "metrics.csv").read_text()
    with pytest.raises(ValueError, match="already holds a run .*resume="):
        tiny["train"](run_dir, [*tiny["formation"], *FAST, "seed=1"])
    assert (run_dir / "metrics.csv").read_text() == rows
    tiny["train"](run_dir, [*tiny["formation"], *FAST, "seed=1", "train.overwrite=true"])
    assert json.loads((run_dir / "summary.json").read_text())["seed"] == 1


def test_ctrl_c_checkpoints_at_the_iteration_boundary_and_resume_finishes(
    tmp_path, tiny, monkeypatch
):
    run_dir = tmp_path / "run"
    original = train_module.iteration

    def interrupted_after_two(run, batch, **kwargs):
        row = original(run, batch, **kwargs)
        if run.iteration == 2:
            os.kill(os.getpid(), signal.SIGINT)
        return row

    monkeypatch.setattr(train_module, "iteration", interrupted_after_two)
    overrides = [*tiny["formation"], *FAST, "train.checkpoint_every=10"]
    with pytest.raises(SystemExit) as stopped:
        tiny["train"](run_dir, overrides)
    assert stopped.value.code == EXIT_INTERRUPTED
    assert load_checkpoint(run_dir)["iteration"] == 2  # saved although checkpoint_every=10
    monkeypatch.setattr(train_module, "iteration", original)
    assert resume(run_dir)["iterations"] == 4
    lines = (run_dir / "metrics.csv").read_text().splitlines()[1:]
    assert [line.split(",")[0] for line in lines] == ["1", "2", "3", "4"]  # no "1.0" after resume


def test_summary_is_written_before_a_failing_optional_output(tmp_path, tiny, monkeypatch):
    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(train_module, "plot_curves", broken)
    with pytest.raises(OSError, match="disk full"):
        tiny["train"](tmp_path / "run", [*tiny["formation"], *FAST])
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["frames"] == 80


def test_a_bot_that_cannot_play_the_evaluation_stops_before_training(tmp_path, tiny):
    with pytest.raises(ValueError, match=r"scripted bot .* needs env.view_radius >= 1, got 0"):
        tiny["train"](
            tmp_path / "run", [*tiny["battle"], *FAST, "env.view_radius=0", "opponent_schedule=[]"]
        )
    assert not (tmp_path / "run" / "metrics.csv").exists()


def test_evaluating_with_views_of_another_size_is_one_sentence(tmp_path, tiny):
    from phalanx.evaluation import evaluate_run

    run_dir = tmp_path / "run"
    tiny["train"](run_dir, [*tiny["formation"], *FAST])
    with pytest.raises(ValueError, match="read 3 view_size per agent, the evaluation env gives 5"):
        evaluate_run(run_dir, ["env.view_radius=2"])


@pytest.mark.parametrize(
    "override",
    [
        "opponent=scripted",
        "eval.opponent=random",
        "opponent_schedule=[{from_frames:8,opponent:random}]",
    ],
)
def test_an_opponent_on_formation_is_refused_not_ignored(override):
    with pytest.raises(ValueError, match="for two-team envs .*formation has no opponent"):
        validate(compose(["env=formation", override]))


@pytest.mark.parametrize("opponent", ["scripted", "self+scripted"])
def test_resume_is_exact_with_the_scripted_bot_as_training_opponent(tmp_path, tiny, opponent):
    overrides = [*tiny["battle"], *FAST, f"opponent={opponent}", "opponent_schedule=[]"]
    tiny["train"](tmp_path / "whole", overrides)
    tiny["train"](tmp_path / "split", [*overrides, "train.stop_after_iterations=2"])
    resume(tmp_path / "split", ["train.stop_after_iterations=null"])

    def rows(name):
        lines = (tmp_path / name / "metrics.csv").read_text().splitlines()
        header = lines[0].split(",")
        keep = [i for i, column in enumerate(header) if not column.startswith("perf/")]
        return [[line.split(",")[i] for i in keep] for line in lines]

    assert rows("split") == rows("whole")


@pytest.mark.parametrize(
    "failure",
    [
        OSError(errno.ENOSPC, "No space left on device"),
        # how torch's zip writer reports a full disk
        RuntimeError("[enforce fail at inline_container.cc:672] . unexpected pos 171377344"),
    ],
)
def test_a_full_disk_keeps_the_last_checkpoint_and_is_one_sentence(
    tmp_path, tiny, capsys, monkeypatch, failure
):
    run_dir = tmp_path / "run"
    real_save, saves = phalanx.checkpoint.torch.save, []

    def save_until_the_disk_fills(payload, path):
        saves.append(path)
        if len(saves) == 3:
            Path(path).write_bytes(b"PK\x03\x04half")  # a partial file, as a full disk leaves
            raise failure
        real_save(payload, path)

    monkeypatch.setattr(phalanx.checkpoint.torch, "save", save_until_the_disk_fills)
    monkeypatch.setattr(phalanx.checkpoint.shutil, "disk_usage", lambda _: SimpleNamespace(free=0))
    with pytest.raises(SystemExit) as stopped:
        main(["train", *tiny["formation"], *FAST, f"hydra.run.dir={run_dir}"])
    assert stopped.value.code == EXIT_FAULT
    error = capsys.readouterr().err.strip()
    assert error.startswith("phalanx train: error: could not write") and "\n" not in error
    assert "no space left on device" in error and f"resume={run_dir}" in error
    assert not (run_dir / "checkpoint.pt.tmp").exists()
    assert load_checkpoint(run_dir)["iteration"] == 2  # the last whole checkpoint
    saves[:] = [None, None]  # the resumed run's first write is the third: it fails too
    assert main(["train", f"resume={run_dir}"]) == EXIT_FAULT
    error = capsys.readouterr().err.strip()
    assert error.startswith("phalanx train: error: could not write") and "\n" not in error
    assert f"resume={run_dir}" in error
    assert load_checkpoint(run_dir)["iteration"] == 2
    monkeypatch.setattr(phalanx.checkpoint.torch, "save", real_save)
    assert resume(run_dir)["iterations"] == 4
