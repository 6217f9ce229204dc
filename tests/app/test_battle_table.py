"""``bench/battle_table.py``: every battle run evaluated against the bots, per-seed values."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_the_table_evaluates_each_run_and_keeps_tags_apart(battle_run: Path, tmp_path) -> None:
    runs = tmp_path / "runs"
    shutil.copytree(battle_run, runs / "0")
    command = [sys.executable, str(ROOT / "bench" / "battle_table.py"), str(runs)]
    command += ["--opponents", "random", "scripted", "--episodes", "2", "--suffix", "2"]
    done = subprocess.run(command, capture_output=True, text=True, check=True, cwd=tmp_path)
    table = json.loads(done.stdout)
    assert table["episodes"] == 2 and list(table["runs"]) == ["ddqn/seed0"]
    for opponent in ("random", "scripted"):
        fields = json.loads((runs / "0" / f"eval_vs_{opponent}2.json").read_text())
        win_rate = table["results"]["ddqn"][opponent]["win_rate"]
        assert win_rate["runs"] == [fields["win_rate"]] and win_rate["std"] == 0.0
    assert not (runs / "0" / "eval_vs_random.json").exists()
