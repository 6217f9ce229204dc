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


def test_reuse_reads_the_evaluations_already_played(battle_run: Path, tmp_path) -> None:
    runs = tmp_path / "runs"
    shutil.copytree(battle_run, runs / "0")
    command = [sys.executable, str(ROOT / "bench" / "battle_table.py"), str(runs)]
    command += ["--opponents", "random", "--episodes", "2"]
    first = json.loads(subprocess.run(command, capture_output=True, text=True, check=True).stdout)
    played = runs / "0" / "eval_vs_random.json"
    fields = json.loads(played.read_text())
    played.write_text(json.dumps({**fields, "win_rate": 0.25}))  # a marker: read, not replayed
    again = subprocess.run([*command, "--reuse"], capture_output=True, text=True, check=True)
    assert json.loads(again.stdout)["results"]["ddqn"]["random"]["win_rate"]["runs"] == [0.25]
    # another episode count is played again, and the file rewritten
    other = [*command[:-1], "3", "--reuse"]
    third = json.loads(subprocess.run(other, capture_output=True, text=True, check=True).stdout)
    assert json.loads(played.read_text())["episodes"] == 3
    assert third["results"]["ddqn"]["random"]["win_rate"]["runs"] != [0.25]
    assert first["results"]["ddqn"]["random"]["win_rate"]["runs"] == [fields["win_rate"]]
