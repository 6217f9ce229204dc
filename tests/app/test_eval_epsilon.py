"""``bench/eval_epsilon.py``: every trained run replayed on validation episodes at each
evaluation epsilon, the same candidates for every learner, the best mean selected."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "bench" / "eval_epsilon.py"
sys.path.insert(0, str(SCRIPT.parent))

from eval_epsilon import select, tag, trained_runs  # noqa: E402
from omegaconf import OmegaConf  # noqa: E402


def test_replays_each_epsilon_on_validation_seeds_and_reuses_them(formation_run, tmp_path):
    runs = tmp_path / "runs"
    shutil.copytree(formation_run, runs / "0")
    command = [sys.executable, str(SCRIPT), str(runs), "--epsilons", "0", "1", "--episodes", "2"]
    first = json.loads(subprocess.run(command, capture_output=True, text=True, check=True).stdout)
    assert first["seed_offset"] == 20000 and first["episodes"] == 2
    mapf = first["results"]["mapf_dqn"]
    for name, epsilon in (("eval_val_eps0.json", "0"), ("eval_val_eps1.json", "1")):
        played = json.loads((runs / "0" / name).read_text())
        assert played["episodes"] == 2
        assert mapf["candidates"][epsilon]["runs"] == [played["coverage"]]
    # the validation episodes are not the final evaluation's (seed + 10000)
    assert not (runs / "0" / "eval.json").exists()
    marker = runs / "0" / "eval_val_eps0.json"
    marker.write_text(json.dumps({**json.loads(marker.read_text()), "coverage": 1.0}))
    again = subprocess.run([*command, "--reuse"], capture_output=True, text=True, check=True)
    reused = json.loads(again.stdout)["results"]["mapf_dqn"]
    assert reused["candidates"]["0"]["runs"] == [1.0] and reused["selected"] == 0.0


def test_selection_takes_the_best_mean_and_the_smaller_epsilon_of_a_tie():
    assert select({0.0: [0.5, 0.7], 0.1: [0.7, 0.7], 0.2: [0.6, 0.6]})["selected"] == 0.1
    assert select({0.2: [0.6], 0.0: [0.6], 0.1: [0.5]})["selected"] == 0.0
    table = select({0.03: [0.5, 0.7]})["candidates"]["0.03"]
    assert table["mean"] == 0.6 and table["runs"] == [0.5, 0.7]
    assert tag(0.03) == "val_eps0p03" and tag(0.0) == "val_eps0"


def test_bots_and_runs_without_their_checkpoint_are_left_out(formation_run, tmp_path):
    for name in ("learner", "bot", "archived"):
        shutil.copytree(formation_run, tmp_path / name)
    bot = OmegaConf.load(tmp_path / "bot" / "config.yaml")
    bot.algo_name = "greedy"
    del bot.algo["exploration"]  # a bot has no evaluation epsilon
    OmegaConf.save(bot, tmp_path / "bot" / "config.yaml")
    (tmp_path / "archived" / "checkpoint.pt").unlink()  # phalanx archive drops it
    assert trained_runs([tmp_path], None) == {"mapf_dqn": [tmp_path / "learner"]}
    assert trained_runs([tmp_path], ["mapf_dqn", "greedy"]) == {"mapf_dqn": [tmp_path / "learner"]}


def test_bad_input_stops_in_one_sentence(tmp_path):
    cases = [
        ([str(tmp_path / "absent")], "run folder"),
        ([str(tmp_path)], "no finished run with its checkpoint.pt"),
        ([str(tmp_path), "--epsilons", "1.5"], "--episodes must be at least 1"),
    ]
    for argv, text in cases:
        done = subprocess.run([sys.executable, str(SCRIPT), *argv], capture_output=True, text=True)
        assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1
        assert done.stderr.startswith(f"eval_epsilon.py: error: {text}")
