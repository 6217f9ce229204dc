"""``phalanx train``: run outputs, exact resume, opponents, the memory flag, the CLI."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from PIL import Image

from phalanx.checkpoint import load_checkpoint
from phalanx.cli import main
from phalanx.config import compose
from phalanx.outputs import read_metrics
from phalanx.train import iteration, setup, train

ROOT = Path(__file__).resolve().parents[2]


def test_train_writes_every_run_output(formation_run: Path) -> None:
    for name in ("config.yaml", "metrics.csv", "checkpoint.pt", "summary.json", "curves.png"):
        assert (formation_run / name).is_file(), name
    rows = read_metrics(formation_run / "metrics.csv")
    assert [row["iteration"] for row in rows] == [1, 2, 3, 4]
    assert [row["frames"] for row in rows] == [20, 40, 60, 80]
    assert all(row["perf/fps"] > 0 and "perf/time_learner" in row for row in rows)
    assert "train/td_loss" in rows[-1] and "train/episode_return" in rows[-1]
    assert "eval/coverage" in rows[1] and "eval/coverage" not in rows[0]
    summary = json.loads((formation_run / "summary.json").read_text())
    assert (summary["env"], summary["algo"], summary["seed"], summary["frames"]) == (
        "formation",
        "mapf_dqn",
        0,
        80,
    )
    assert summary["wall_time_s"] > 0
    assert {"coverage", "success_rate", "return", "steps"} <= set(summary["eval"])
    assert 0.0 <= summary["eval"]["coverage"] <= 1.0 and summary["eval"]["steps"] <= 10
    gif = Image.open(formation_run / "episode.gif")
    assert gif.n_frames > 1
    assert Image.open(formation_run / "curves.png").format == "PNG"
    checkpoint = load_checkpoint(formation_run)
    assert checkpoint["iteration"] == 4 and checkpoint["frames"] == 80
    assert set(checkpoint["learners"]) == {"team0"}


def _comparable(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in row.items() if not k.startswith("perf/")} for row in rows]


def test_resume_continues_to_the_same_metrics(tmp_path: Path, tiny: dict) -> None:
    tiny_train, battle = tiny["train"], tiny["battle"]
    whole, split = tmp_path / "whole", tmp_path / "split"
    tiny_train(whole, battle)
    stopped = tiny_train(split, [*battle, "train.stop_after_iterations=2"])
    assert stopped == {"stopped_at_iteration": 2, "frames": 60}
    assert len(read_metrics(split / "metrics.csv")) == 2
    assert main(["train", f"resume={split}", "train.stop_after_iterations=null"]) == 0
    expected = _comparable(read_metrics(whole / "metrics.csv"))
    assert len(expected) == 4 and "train/red/td_loss" in expected[-1]
    assert _comparable(read_metrics(split / "metrics.csv")) == expected
    whole_eval = json.loads((whole / "summary.json").read_text())["eval"]
    assert json.loads((split / "summary.json").read_text())["eval"] == whole_eval


def test_final_replay_false_keeps_the_weights_and_refuses_resume(
    tmp_path: Path, tiny: dict, capsys
) -> None:
    tiny_train, battle = tiny["train"], tiny["battle"]
    full, light = tmp_path / "full", tmp_path / "light"
    tiny_train(full, [*battle, "train.total_frames=60"])
    tiny_train(light, [*battle, "train.total_frames=60", "train.final_replay=false"])
    kept, dropped = load_checkpoint(full), load_checkpoint(light)
    assert kept["replay"] and not dropped["replay"]
    for group in ("red", "blue"):
        assert "buffer" in kept["learners"][group]
        assert set(dropped["learners"][group]) == set(kept["learners"][group]) - {"buffer"}
        for name, value in kept["learners"][group]["loss"].items():
            assert torch.equal(value, dropped["learners"][group]["loss"][name]), name
    assert (light / "checkpoint.pt").stat().st_size < (full / "checkpoint.pt").stat().st_size / 2
    evaluations = []
    for run_dir in (light, full):
        assert main(["evaluate", str(run_dir), "episodes=1"]) == 0
        evaluations.append(json.loads(capsys.readouterr().out.splitlines()[-1]))
    assert evaluations[0] == evaluations[1]  # same weights, same seeded episode
    assert main(["train", f"resume={light}", "train.total_frames=90"]) == 2
    assert "without its replay memories" in capsys.readouterr().err


def test_random_opponent_trains_only_the_first_team(tmp_path: Path, tiny: dict) -> None:
    random_dir = tmp_path / "random"
    tiny["train"](random_dir, [*tiny["battle"], "opponent=random", "train.total_frames=60"])
    rows = read_metrics(random_dir / "metrics.csv")
    assert "train/td_loss" in rows[-1] and not any("blue" in name for name in rows[-1])


def test_frozen_run_trained_against_a_bot_plays_its_first_team(tmp_path: Path, tiny: dict) -> None:
    tiny_train, battle = tiny["train"], tiny["battle"]
    source_dir, frozen_dir = tmp_path / "source", tmp_path / "frozen"
    tiny_train(source_dir, [*battle, "opponent=random", "train.total_frames=60"])
    tiny_train(frozen_dir, [*battle, f"opponent={source_dir}", "train.total_frames=60"])
    source_red = load_checkpoint(source_dir)["learners"]["red"]["loss"]
    frozen_blue = load_checkpoint(frozen_dir)["learners"]["blue"]["loss"]
    assert source_red.keys() == frozen_blue.keys()
    for name, value in source_red.items():
        assert torch.equal(value, frozen_blue[name]), name


def test_clear_memory_each_episode_empties_the_memories(tmp_path: Path, tiny: dict) -> None:
    cfg = compose([*tiny["formation"], "train.clear_memory_each_episode=true"])
    run = setup(cfg, tmp_path / "run")
    batch = next(iter(run.collector))
    iteration(run, batch, collect_time=0.0)
    run.collector.shutdown()
    assert len(run.learners["team0"].buffer) == 0


def test_cli_train_subprocess(tmp_path: Path, tiny: dict) -> None:
    run_dir = tmp_path / "cli"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    result = subprocess.run(
        [sys.executable, "-m", "phalanx", "train", *tiny["formation"], f"hydra.run.dir={run_dir}"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    lines = result.stdout.strip().splitlines()[-3:]
    assert lines[0].startswith("GIF:") and lines[0].endswith("episode.gif")
    assert lines[1].startswith("Curves:") and lines[2].startswith("Summary:")
    assert (run_dir / "summary.json").is_file() and (run_dir / ".hydra").is_dir()


@pytest.mark.parametrize("algo", ["mapf_dqn", "ddqn"])
def test_recurrent_learners_train_and_evaluate(tmp_path: Path, tiny: dict, algo: str) -> None:
    overrides = [o for o in tiny["formation"] if o != "algo=mapf_dqn"]
    extra = ["env.history=true", "env.history_frames=3", "algo.recurrent=true"]
    summary = tiny["train"](tmp_path / algo, [*overrides, f"algo={algo}", *extra])
    assert summary["frames"] == 80 and 0.0 <= summary["eval"]["coverage"] <= 1.0
    cfg = compose([*overrides, f"algo={algo}", *extra])
    run = setup(cfg, tmp_path / "setup")
    run.collector.shutdown()
    assert run.learners["team0"].net.params["recurrent", "input_gates", "kernel"].shape[-2] == 3 * 9


def test_eval_env_changes_only_the_evaluation_env(tmp_path: Path, tiny: dict) -> None:
    cfg = compose([*tiny["formation"], "+eval.env.height=12", "+eval.env.width=14"])
    run = setup(cfg, tmp_path / "run")
    run.collector.shutdown()
    assert (run.env.height, run.env.width) == (8, 8)
    assert (run.eval_env.height, run.eval_env.width) == (12, 14)


def test_bots_skip_training_and_only_evaluate(tmp_path: Path, tiny: dict) -> None:
    overrides = [o for o in tiny["formation"] if not o.startswith("algo")]
    summary = tiny["train"](tmp_path / "greedy", [*overrides, "algo=greedy"])
    assert summary["frames"] == 0 and summary["algo"] == "greedy"
    assert 0.0 <= summary["eval"]["coverage"] <= 1.0
    assert read_metrics(tmp_path / "greedy" / "metrics.csv") == []


def test_eval_opponent_is_a_fixed_yardstick(tmp_path: Path, tiny: dict) -> None:
    cfg = compose([*tiny["battle"], "eval.opponent=scripted"])
    run = setup(cfg, tmp_path / "run")
    run.collector.shutdown()
    assert type(run.eval_learners["blue"].policy(explore=False)).__name__ == "ScriptedBattlePolicy"
    assert run.learners["blue"].trains and run.eval_learners["red"] is run.learners["red"]


def test_external_env_copies_in_worker_processes_train_and_checkpoint(tmp_path: Path) -> None:
    """``env.parallel=true``: MAgent2's copies in a torchrl ParallelEnv train and checkpoint
    (the RNG states skip the workers); the evaluation env, in this process, draws the GIF."""
    pytest.importorskip("magent2")
    overrides = [
        "env=magent2_battle",
        "env.map_size=12",
        "env.max_cycles=30",
        "env.parallel=true",
        "algo=ddqn",
        "algo.learning_starts=10",
        "algo.hidden_sizes=[16]",
        "opponent=random",
        "collector.num_envs=2",
        "collector.frames_per_batch=20",
        "train.total_frames=40",
        "train.progress=false",
        "eval.every=2",
        "eval.episodes=2",
        "eval.final_episodes=2",
        "threads=1",
    ]
    summary = train(compose(overrides), tmp_path / "run")
    assert summary["frames"] == 40 and 0.0 <= summary["eval"]["win_rate"] <= 1.0
    assert [row["iteration"] for row in read_metrics(tmp_path / "run" / "metrics.csv")] == [1, 2]
    assert "rng" in load_checkpoint(tmp_path / "run")
    assert (tmp_path / "run" / "episode.gif").is_file()
