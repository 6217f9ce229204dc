"""Bench scripts still run: the learner throughput bench at tiny sizes, with a GRU variant; the
figures script pools several directories and refuses a missing one in one sentence; bad input
to any bench script stops in one sentence with exit code 2."""

import json
import os
import subprocess
import sys
from pathlib import Path

from run_folders import write_run

BENCH = Path(__file__).resolve().parents[1] / "bench"


def test_learner_throughput_measures_every_variant():
    command = [
        sys.executable,
        str(BENCH / "learner_throughput.py"),
        "--agents=3",
        "--batch=4",
        "--updates=1",
        "--steps=4",
        "--variant=gru:recurrent=true,sequence_length=2,hidden_sizes=[8],batch=2,history=false",
    ]
    done = subprocess.run(
        command, capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"}
    )
    assert done.returncode == 0, done.stderr[-2000:]
    lines = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    assert [line["variant"] for line in lines] == ["base", "gru"]
    assert lines[0]["agent_samples_per_update"] == 4 * 3  # per-agent nets: a batch each
    assert lines[1]["agent_samples_per_update"] == 2 * 3 * 2  # sequences of 2 steps
    assert lines[1]["options"] == {"recurrent": True, "sequence_length": 2, "hidden_sizes": [8]}
    assert all(line["agent_transitions_trained_per_s"] > 0 for line in lines)


def test_learner_limit_counts_the_arithmetic_and_the_replay_memory():
    sys.path.insert(0, str(BENCH))
    import torch
    from learner_limit import FlopCount

    with FlopCount() as counter:
        torch.randn(4, 3) @ torch.randn(3, 5)
    assert counter.total == 2 * 4 * 3 * 5
    command = [sys.executable, str(BENCH / "learner_limit.py"), "--grids=8", "--agents=3"]
    done = subprocess.run(
        [*command, "--steps=1"],
        capture_output=True,
        text=True,
        env={**os.environ, "OMP_NUM_THREADS": "1"},
    )
    assert done.returncode == 0, done.stderr[-2000:]
    (line,) = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    assert line["agents"] == 3 and line["gflop_per_update"] > 0
    assert 0 < line["of_peak"] < 1.5 and line["replay_bytes_per_transition"] > 0


def _figures(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(BENCH / "figures.py"), *args], capture_output=True, text=True
    )


def test_figures_pool_several_directories_and_refuse_a_missing_one(tmp_path: Path):
    for seed, coverage in enumerate([0.4, 0.6]):
        write_run(tmp_path / "a" / str(seed), algo="mapf_dqn", seed=seed, view=1, coverage=coverage)
    write_run(tmp_path / "b" / "0", algo="random", seed=0, view=3, coverage=0.3)
    out = tmp_path / "k.png"
    common = ["--against", "env.view_radius", "--fields", "coverage", "--algos", "random"]
    alone = _figures(str(tmp_path / "a"), *common, "--out", str(out))
    assert alone.returncode == 2 and "no runs of algos ['random']" in alone.stderr
    assert len(alone.stderr.strip().splitlines()) == 1 and not out.exists()
    pooled = _figures(str(tmp_path / "a"), str(tmp_path / "b"), *common, "--out", str(out))
    assert pooled.returncode == 0, pooled.stderr[-2000:]
    assert json.loads(pooled.stdout) == {"figure": str(out)} and out.stat().st_size > 0
    missing = _figures(str(tmp_path / "a"), str(tmp_path / "c"), *common, "--out", str(out))
    assert missing.returncode == 2 and "does not exist" in missing.stderr
    assert len(missing.stderr.strip().splitlines()) == 1


def test_bench_scripts_stop_bad_input_in_one_sentence(tmp_path: Path):
    broken, listed = tmp_path / "broken.yaml", tmp_path / "listed.yaml"
    broken.write_text("spaces: [dqn\n")
    listed.write_text("- dqn\n")
    cases = [
        (["vs_benchmarl.py", "--frames", "7"], "vs_benchmarl.py: error: --frames must be"),
        (
            ["vs_benchmarl.py", "--phalanx", "qmix2", "--out", str(tmp_path)],
            "vs_benchmarl.py: error: unknown method 'qmix2'",
        ),
        (["tune.py", "--algos", "nosuch", "--out", str(tmp_path)], "tune.py: error: no tuning"),
        (
            ["sanity.py", "--algos", "dqn", "--set", "algo.nosuch=1", "--out", str(tmp_path)],
            "sanity.py: error: Could not override 'algo.nosuch'",
        ),
        (
            ["tune.py", "--algos", "dqn", "--spaces", str(broken)],
            f"tune.py: error: tuning file {str(broken)!r} is not valid YAML at line 1",
        ),
        (
            ["tune.py", "--algos", "dqn", "--spaces", str(listed)],
            f"tune.py: error: tuning file {str(listed)!r} needs a mapping 'spaces'",
        ),
        (
            ["tune.py", "--algos", "dqn", "--spaces", str(tmp_path / "absent.yaml")],
            "tune.py: error: tuning file",
        ),
    ]
    for argv, start in cases:
        done = subprocess.run(
            [sys.executable, str(BENCH / argv[0]), *argv[1:]], capture_output=True, text=True
        )
        assert done.returncode == 2, (argv, done.stderr[-2000:])
        assert done.stderr.startswith(start) and len(done.stderr.strip().splitlines()) == 1
