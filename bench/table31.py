"""Thesis table 3.1 at CPU scale from battle runs: team Double DQN against the view radius.

One row per (team size, view radius), mean ± sample std over the seeds found (not a test;
prints the markdown table, and the rows as JSON with ``--json``):

- training columns, from ``metrics.csv``: TD loss and Q of each team and the red return per
  agent, averaged over the last ``--window`` iterations at or before ``--until-frames`` (the end
  of the self-play phase of the quick preset's opponent schedule: 80,000 frames);
- evaluation columns, from ``eval_<tag>.json`` (``phalanx evaluate <run> opponent=self
  episodes=50 tag=self``): red agents alive at the end (the last point of ``alive_by_step``
  times the team size), the alive ratio φ, the episode steps and red's win rate.

    python bench/table31.py multirun/t31 --tag self
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from phalanx.report import RunRecord, find_runs, mean_std

TRAINING = {
    "loss red": "train/red/td_loss",
    "loss blue": "train/blue/td_loss",
    "Q red": "train/red/q_mean",
    "Q blue": "train/blue/q_mean",
    "red return per agent": "train/episode_return",
}
EVALUATION = ("red alive", "phi", "steps", "red wins")


def run_values(run: RunRecord, tag: str, until_frames: float, window: int) -> dict[str, float]:
    """The table's columns for one run."""
    rows = [row for row in run.metrics if row.get("frames", np.inf) <= until_frames][-window:]
    if not rows:
        raise SystemExit(f"{run.path} logged no iteration at or before {until_frames} frames.")
    values = {name: float(np.mean([row[key] for row in rows])) for name, key in TRAINING.items()}
    if tag not in run.tagged:
        raise SystemExit(f"{run.path} has no eval_{tag}.json: run phalanx evaluate ... tag={tag}.")
    evaluation = run.tagged[tag]
    values["red alive"] = evaluation["alive_by_step"][-1] * run.config["env.n_per_team"]
    values["phi"] = evaluation["alive_ratio"]
    values["steps"] = evaluation["steps"]
    values["red wins"] = evaluation["win_rate"]
    return values


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path, help="a directory of battle runs")
    parser.add_argument("--tag", default="self", help="the evaluation tag (eval_<tag>.json)")
    parser.add_argument("--until-frames", type=float, default=80_000)
    parser.add_argument("--window", type=int, default=10)
    parser.add_argument("--json", action="store_true", help="also print the rows as JSON")
    args = parser.parse_args()
    groups: dict[tuple[int, int], list[dict[str, float]]] = defaultdict(list)
    for run in find_runs(args.root):
        if run.summary["env"] != "battle":
            continue
        key = (run.config["env.n_per_team"], run.config["env.view_radius"])
        groups[key].append(run_values(run, args.tag, args.until_frames, args.window))
    if not groups:
        raise SystemExit(f"no battle runs below {args.root}.")
    columns = [*TRAINING, *EVALUATION]
    print("| per team | k | seeds | " + " | ".join(columns) + " |")
    print("|" + "---|" * (len(columns) + 3))
    table = []
    for (size, radius), entries in sorted(groups.items()):
        stats = {name: mean_std([entry[name] for entry in entries]) for name in columns}
        cells = [f"{mean:.2f} ± {std:.2f}" for mean, std in stats.values()]
        print(f"| {size} | {radius} | {len(entries)} | " + " | ".join(cells) + " |")
        table.append({"n_per_team": size, "k": radius, "seeds": len(entries), **stats})
    if args.json:
        print(json.dumps(table, indent=1))


if __name__ == "__main__":
    main()
