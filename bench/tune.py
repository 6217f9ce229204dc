"""Equal tuning: every learner gets the same number of candidate settings (its space in
``bench/tuning.yaml``), each trained on the same seeds and frame budget, and is scored on
**validation** episodes, random patterns of its training distribution with evaluation seeds of
their own (``eval.seed_offset``), never on the zero-shot test shapes (``eval.zero_shot=[]``).
Prints JSON: per learner, every candidate's mean ± std over seeds and the selected one (the
best mean; ties: the first in the space's order).

    python bench/tune.py --algos mapf_dqn centralized maddpg ddqn            # the quick preset
    python bench/tune.py --algos ddqn --seeds 0 --set train.total_frames=20000 --out /tmp/tune

Each run is kept under ``--out`` (``<algo>/<candidate>_s<seed>``), so ``phalanx archive`` can
keep a tuning for RESULTS.md. Run again with the same ``--out``, a tuning that was stopped goes
on: a finished run is read from its ``summary.json``, an interrupted one resumes from its
checkpoint, and only the missing ones are trained. A learner whose space holds another number
of candidates than the others' stops the tuning before it starts (the same budget for every
learner).
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import tempfile
from pathlib import Path

import torch

from phalanx.checkpoint import CHECKPOINT
from phalanx.cli import one_line, stop, usage_errors
from phalanx.config import EvalConfig, compose
from phalanx.outputs import record_overrides
from phalanx.report import mean_std, read_yaml
from phalanx.train import resume, train

#: the tuning spaces, one per learner: key -> candidate values.
SPACES = Path(__file__).with_name("tuning.yaml")
#: evaluation seeds of the validation episodes: ``seed + VALIDATION_OFFSET``, the same ones as
#: ``eval.select=best`` chooses on (the training-time evaluations use ``seed + 10000``; no test
#: shape is ever played).
VALIDATION_OFFSET = EvalConfig.validation_seed_offset


def read_spaces(path: Path) -> dict[str, dict[str, list]]:
    """The ``spaces`` mapping of a tuning file: learner -> key -> candidate values."""
    document = read_yaml(path, "tuning file")
    spaces = document.get("spaces") if isinstance(document, dict) else None
    if not isinstance(spaces, dict) or not all(isinstance(s, dict) for s in spaces.values()):
        raise ValueError(
            f"tuning file {str(path)!r} needs a mapping 'spaces': learner -> key -> candidates."
        )
    return spaces


def candidates(space: dict[str, list]) -> list[dict[str, object]]:
    """Every combination of the space's values, in the space's order."""
    keys = list(space)
    return [dict(zip(keys, values, strict=True)) for values in itertools.product(*space.values())]


def label(candidate: dict[str, object]) -> str:
    return ",".join(f"{key.removeprefix('algo.')}={value}" for key, value in candidate.items())


def validation_score(algo: str, candidate: dict, seed: int, extra: list[str], root: Path) -> float:
    """Final validation coverage (or return, for envs without coverage) of one run: read from a
    finished run in its folder, continued from an interrupted one's checkpoint, or trained."""
    run_dir = root / algo / f"{label(candidate)}_s{seed}"
    if (run_dir / "summary.json").exists():
        summary = json.loads((run_dir / "summary.json").read_text())
    else:
        overrides = run_overrides(algo, candidate, seed, extra)
        if (run_dir / CHECKPOINT).exists():
            summary = resume(run_dir)
        else:
            summary = train(compose(overrides), run_dir)
        record_overrides(run_dir, overrides)
    return validation_value(summary["eval"])


def validation_value(fields: dict) -> float:
    """The score of an evaluation's fields: coverage, or return for envs without coverage."""
    return float(fields["coverage"] if "coverage" in fields else fields["return"])


def run_overrides(algo: str, candidate: dict, seed: int, extra: list[str]) -> list[str]:
    """The overrides of one tuning run: validation evaluations only, no test shape."""
    return [
        f"algo={algo}",
        f"seed={seed}",
        "train.progress=false",
        "eval.zero_shot=[]",
        "eval.gif=false",
        f"eval.seed_offset={VALIDATION_OFFSET}",
        *extra,
        *(f"{key}={value}" for key, value in candidate.items()),
    ]


def summarize(values: list[float]) -> dict:
    """Mean and sample std over seeds (:func:`phalanx.report.mean_std`), and the values."""
    mean, std = mean_std(values)
    return {"mean": round(mean, 4), "std": round(std, 4), "runs": values}


def tune(algos: list[str], seeds: list[int], extra: list[str], root: Path, spaces: dict) -> dict:
    """``{algo: {"candidates": [...], "selected": {...}}}`` (module docstring)."""
    missing = [algo for algo in algos if algo not in spaces]
    if missing:
        raise ValueError(f"no tuning space for {missing} in {SPACES.name}; add one.")
    sizes = {algo: len(candidates(spaces[algo])) for algo in algos}
    if len(set(sizes.values())) > 1:
        raise ValueError(f"the learners' spaces differ in size ({sizes}): tune them alike.")
    results = {}
    for algo in algos:
        table = []
        for candidate in candidates(spaces[algo]):
            scores = [validation_score(algo, candidate, seed, extra, root) for seed in seeds]
            table.append({"values": candidate, "validation": summarize(scores)})
        best = max(table, key=lambda row: row["validation"]["mean"])  # first of equal means
        results[algo] = {"candidates": table, "selected": best}
    return results


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algos", nargs="+", required=True)
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--spaces", type=Path, default=SPACES)
    parser.add_argument("--out", type=Path, default=None, help="keep the runs here")
    args = parser.parse_args()
    torch.set_num_threads(1)
    root = args.out or Path(tempfile.mkdtemp(prefix="phalanx-tune-"))
    try:
        results = tune(args.algos, args.seeds, args.set, root, read_spaces(args.spaces))
    except usage_errors() as error:
        stop("tune.py", one_line(error))
    print(json.dumps({"seeds": args.seeds, "set": args.set, "runs": str(root), **results}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
