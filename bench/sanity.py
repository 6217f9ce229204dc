"""Does every learner learn? The tiny formation of ``experiment=sanity`` (6x6, 2 agents, 2
landmarks, 20 steps), every learner and the yardsticks on the same seeds (prints JSON; not a
test: ``tests/app/test_sanity.py`` runs a short version).

A learner passes when its final coverage (mean over seeds) is at least ``random + 0.3`` and
within 0.1 of the greedy bot's, on the same evaluation episodes.

    python bench/sanity.py                          # every learner, seeds 0-2
    python bench/sanity.py --algos maddpg --seeds 0 --set algo.critic_warmup=200
    python bench/sanity.py --out runs/sanity           # keep the runs (metrics.csv, curves.png)

With ``--out``, finished runs are read back from their ``summary.json``: a stopped bench goes
on where it stopped.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import torch

from phalanx.algorithms import ALGOS
from phalanx.cli import one_line, stop, usage_errors
from phalanx.config import compose
from phalanx.outputs import record_overrides
from phalanx.train import train

LEARNERS = (
    "dqn",
    "ddqn",
    "dueling_dqn",
    "dueling_ddqn",
    "ctdt",
    "mapf_dqn",
    "centralized",
    "maddpg",
)
YARDSTICKS = ("random", "greedy")


def sanity_overrides(algo: str, seed: int, extra: list[str]) -> list[str]:
    """The run's overrides: ``experiment=sanity``, and ``extra`` for the learners (not the
    bots)."""
    overrides = ["experiment=sanity", f"algo={algo}", f"seed={seed}", "train.progress=false"]
    return [*overrides, *(extra if algo in LEARNERS else [])]


def coverage(algo: str, seed: int, extra: list[str], root: Path) -> tuple[float, float]:
    """Final coverage and training seconds of one ``experiment=sanity`` run; a finished run
    under ``root`` (its ``summary.json``) is read back, not trained again."""
    run_dir = root / f"{algo}_s{seed}"
    overrides = sanity_overrides(algo, seed, extra)
    if (run_dir / "summary.json").is_file():
        summary = json.loads((run_dir / "summary.json").read_text())
        seconds = float(summary["wall_time_s"])
    else:
        started = time.perf_counter()
        summary = train(compose(overrides), run_dir)
        seconds = time.perf_counter() - started
    record_overrides(run_dir, overrides)
    return float(summary["eval"]["coverage"]), seconds


def summarize(values: list[float]) -> dict[str, float]:
    std = statistics.stdev(values) if len(values) > 1 else 0.0
    return {"mean": round(statistics.fmean(values), 3), "std": round(std, 3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algos", nargs="+", default=list(LEARNERS), choices=sorted(ALGOS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--out", type=Path, default=None, help="keep the runs here")
    args = parser.parse_args()
    torch.set_num_threads(1)
    results = {}
    try:  # every learner's --set checked before anything trains
        for algo in args.algos:
            compose(sanity_overrides(algo, args.seeds[0], args.set))
    except usage_errors() as error:
        stop("sanity.py", one_line(error))
    with tempfile.TemporaryDirectory() as scratch:
        root = args.out or Path(scratch)
        for algo in [*YARDSTICKS, *args.algos]:
            try:
                runs = [coverage(algo, seed, args.set, root) for seed in args.seeds]
            except usage_errors() as error:
                stop("sanity.py", one_line(error))
            results[algo] = {
                "coverage": summarize([value for value, _ in runs]),
                "runs": [round(value, 3) for value, _ in runs],
                "seconds": round(sum(seconds for _, seconds in runs), 1),
            }
    floor = results["random"]["coverage"]["mean"] + 0.3
    ceiling = results["greedy"]["coverage"]["mean"] - 0.1
    for algo in args.algos:
        mean = results[algo]["coverage"]["mean"]
        results[algo]["passes"] = bool(mean >= floor and mean >= ceiling)
    print(json.dumps({"seeds": args.seeds, "set": args.set, "results": results}))


if __name__ == "__main__":
    main()
