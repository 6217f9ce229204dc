"""Bench scripts still run: the learner throughput bench at tiny sizes, with a GRU variant."""

import json
import os
import subprocess
import sys
from pathlib import Path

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
