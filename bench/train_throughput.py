"""Training throughput of the ``quick`` presets: agent transitions per second, time split.

Runs a few training iterations of each preset (no evaluation, no GIF) and prints one JSON line
per preset: env frames and agent transitions per second, and the share of the time spent in
the env + policy (collector), the replay memory (extend) and the learner (optimizer steps).
The first iteration (allocation, first memory fill) is left out of the means. On a shared
machine wall-clock rates depend on the neighbours: ``agent_steps_per_cpu_s`` divides every
agent transition collected by the process CPU time of the whole run (set-up and first
iteration included), which does not.

    python bench/train_throughput.py                       # formation/mapf_dqn, battle/dueling_ddqn
    python bench/train_throughput.py --iterations 6 --presets formation:ddqn
    python bench/train_throughput.py -- collector.num_envs=16   # extra overrides for every preset
    python bench/train_throughput.py --presets formation:ddqn --workers 1 2   # collector processes

With ``--workers`` each preset runs once per value of ``collector.num_workers``, side by side in
one invocation; there the wall-clock rates are the measure (``cpu_s`` counts this process only,
not the workers').
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import torch

from phalanx.config import compose
from phalanx.outputs import read_metrics
from phalanx.train import train

DEFAULT_PRESETS = ("formation:mapf_dqn", "battle:dueling_ddqn")
PARTS = ("env_collect", "buffer", "learner")


def measure(env: str, algo: str, *, iterations: int, overrides: list[str]) -> dict:
    """Train ``iterations`` iterations of ``experiment=quick`` and summarize ``perf/...``."""
    cfg = compose(
        [
            f"env={env}",
            f"algo={algo}",
            "experiment=quick",
            "train.progress=false",
            "eval.every=0",
            "eval.gif=false",
            f"train.stop_after_iterations={iterations}",
            *overrides,
        ]
    )
    with tempfile.TemporaryDirectory() as run_dir:
        cpu_start = time.process_time()
        train(cfg, Path(run_dir))
        cpu_s = time.process_time() - cpu_start
        rows = read_metrics(Path(run_dir) / "metrics.csv")
    timed = rows[1:] or rows
    seconds = {part: sum(row[f"perf/time_{part}"] for row in timed) for part in PARTS}
    total = sum(seconds.values())
    agents_per_frame = rows[-1]["perf/agent_steps_per_s"] / rows[-1]["perf/fps"]
    return {
        "env": env,
        "algo": algo,
        "iterations_timed": len(timed),
        "frames_per_iteration": rows[0]["frames"],
        "fps": statistics.mean(row["perf/fps"] for row in timed),
        "agent_steps_per_s": statistics.mean(row["perf/agent_steps_per_s"] for row in timed),
        "seconds_per_iteration": total / len(timed),
        "time_share": {part: seconds[part] / total for part in PARTS},
        "cpu_s": cpu_s,
        "agent_steps_per_cpu_s": rows[-1]["frames"] * agents_per_frame / cpu_s,
        "torch_threads": torch.get_num_threads(),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=4, help="iterations per preset")
    parser.add_argument("--presets", nargs="+", default=list(DEFAULT_PRESETS), help="env:algo")
    parser.add_argument("--workers", nargs="+", type=int, default=None, help="num_workers values")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides for every preset")
    args = parser.parse_args()
    for preset in args.presets:
        env, algo = preset.split(":")
        for workers in args.workers or [None]:
            extra = [] if workers is None else [f"collector.num_workers={workers}"]
            result = measure(
                env, algo, iterations=args.iterations, overrides=[*args.overrides, *extra]
            )
            print(json.dumps({**result, **({"workers": workers} if workers else {})}))


if __name__ == "__main__":
    main()
