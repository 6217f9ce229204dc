"""Torch threads and OpenMP's wait policy on an idle and on a shared machine (prints JSON; not a
test).

Times one short main-job training (``experiment=quick algo=mapf_dqn``, ``--frames`` frames, no
zero-shot, no GIF) in a fresh process for each setting: ``threads`` 1 or 2, and
``OMP_WAIT_POLICY`` ``ACTIVE`` (idle threads spin) or ``PASSIVE`` (they sleep; what
``phalanx`` sets unless the environment says otherwise). With ``--busy N`` it first starts N
processes that keep one core each busy, as neighbours on a shared machine do, and stops them at
the end. Settings run one after another, in one run, so their ratios are comparable.

    python bench/threads.py                  # idle
    python bench/threads.py --busy 2         # beside two busy processes
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from phalanx.cli import stop

SETTINGS = ((1, "PASSIVE"), (2, "ACTIVE"), (2, "PASSIVE"))
BUSY = "while True: pass"


def time_training(threads: int, policy: str, frames: int, root: Path) -> float:
    overrides = [
        "experiment=quick",
        "algo=mapf_dqn",
        f"train.total_frames={frames}",
        "eval.every=1000",
        "eval.final_episodes=8",
        "eval.zero_shot=[]",
        "eval.gif=false",
        "train.progress=false",
        f"threads={threads}",
        f"hydra.run.dir={root / f'{threads}_{policy}'}",
    ]
    env = {**os.environ, "OMP_WAIT_POLICY": policy, "RL_WARNINGS": "False"}
    started = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "phalanx", "train", *overrides], env=env, capture_output=True
    )
    if done.returncode != 0:
        tail = done.stderr.decode().strip().splitlines() or ["no output"]
        stop("threads.py", f"training with {threads} thread(s), {policy} failed: {tail[-1]}")
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=12_000)
    parser.add_argument("--busy", type=int, default=0, help="busy neighbour processes")
    args = parser.parse_args()
    neighbours = [subprocess.Popen([sys.executable, "-c", BUSY]) for _ in range(args.busy)]
    try:
        with tempfile.TemporaryDirectory() as root:
            seconds = {
                f"threads={threads} OMP_WAIT_POLICY={policy}": round(
                    time_training(threads, policy, args.frames, Path(root)), 1
                )
                for threads, policy in SETTINGS
            }
    finally:
        for process in neighbours:
            process.kill()
    report = {"frames": args.frames, "busy_neighbours": args.busy, "cpus": os.cpu_count()}
    print(json.dumps({**report, "seconds": seconds}))


if __name__ == "__main__":
    main()
