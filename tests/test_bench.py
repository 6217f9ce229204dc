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
