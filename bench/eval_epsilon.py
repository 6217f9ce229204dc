"""Equal tuning of the evaluation epsilon: every trained run replays **validation** episodes
(random patterns of its training distribution, evaluation seeds ``seed + 20000``, never a test
shape) once per candidate ``algo.exploration.eval_epsilon`` (the same candidates for every
learner), and each learner gets the candidate with the best mean over its runs (ties: the
smaller epsilon). Prints JSON: per learner, each candidate's mean ± std over runs, the per-run
values and the selected epsilon.

    python bench/eval_epsilon.py runs/comparison --algos mapf_dqn ddqn centralized maddpg
    python bench/eval_epsilon.py runs/ --epsilons 0 0.05 --episodes 8 --set eval.select=last

An epsilon-greedy evaluation takes, for each agent at each step, a uniform random action with
probability epsilon instead of its network's choice: no rule chooses the moves. Every replay is
kept as the run's ``eval_val_eps<epsilon>.json`` (``0.03`` -> ``0p03``); ``--reuse`` reads one
that holds ``--episodes`` episodes instead of playing it again (evaluations are deterministic).
The runs need their ``checkpoint.pt`` (``phalanx archive`` drops it).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import torch
from omegaconf import OmegaConf
from tune import VALIDATION_OFFSET, summarize, validation_value

from phalanx.checkpoint import CHECKPOINT
from phalanx.cli import one_line, stop, usage_errors
from phalanx.evaluation import evaluate_run

EPSILONS = (0.0, 0.01, 0.03, 0.1, 0.2, 0.3)


def trained_runs(roots: list[Path], algos: list[str] | None) -> dict[str, list[Path]]:
    """``algo -> run dirs`` of the finished learner runs below ``roots`` that kept their
    checkpoint (bots, which have no evaluation epsilon, are left out)."""
    runs: dict[str, list[Path]] = {}
    for root in roots:
        if not root.is_dir():
            raise ValueError(f"run folder {str(root)!r} is not a directory.")
        for summary in sorted(root.rglob("summary.json")):
            run_dir = summary.parent
            if not (run_dir / CHECKPOINT).is_file():
                continue
            saved = OmegaConf.load(run_dir / "config.yaml")
            algo = str(saved.algo_name)
            if "exploration" in saved.algo and (algos is None or algo in algos):
                runs.setdefault(algo, []).append(run_dir)
    if not runs:
        raise ValueError(f"no finished run with its {CHECKPOINT} below {[str(r) for r in roots]}.")
    return runs


def tag(epsilon: float) -> str:
    """``val_eps0p03`` for 0.03: a tag ``phalanx evaluate`` accepts."""
    return "val_eps" + f"{epsilon:g}".replace(".", "p")


def validation_score(run_dir: Path, epsilon: float, args: argparse.Namespace) -> float:
    """Coverage (or return, for envs without coverage) of the run's validation episodes."""
    path = run_dir / f"eval_{tag(epsilon)}.json"
    fields = json.loads(path.read_text()) if args.reuse and path.is_file() else {}
    if fields.get("episodes") != args.episodes:
        overrides = [
            *args.set,
            f"eval.seed_offset={VALIDATION_OFFSET}",
            f"episodes={args.episodes}",
            f"algo.exploration.eval_epsilon={epsilon}",
            f"tag={tag(epsilon)}",
            "gif=false",
        ]
        fields = evaluate_run(run_dir, overrides)
    return validation_value(fields)


def select(scores: dict[float, list[float]]) -> dict:
    """Each candidate's mean ± std over runs and the best mean's epsilon (ties: the smaller)."""
    table = {f"{epsilon:g}": summarize(values) for epsilon, values in scores.items()}
    best = max(sorted(scores), key=lambda e: (table[f"{e:g}"]["mean"], -e))
    return {"candidates": table, "selected": best}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("roots", nargs="+", type=Path, help="folders holding trained runs")
    parser.add_argument("--epsilons", nargs="+", type=float, default=list(EPSILONS))
    parser.add_argument("--episodes", type=int, default=32, help="validation episodes per run")
    parser.add_argument("--algos", nargs="+", help="only these learners' runs")
    parser.add_argument(
        "--set", nargs="*", default=[], help="overrides of every replay (e.g. eval.select=last)"
    )
    parser.add_argument("--reuse", action="store_true", help="read eval_val_eps*.json files")
    args = parser.parse_args()
    if args.episodes < 1 or any(not 0.0 <= e <= 1.0 for e in args.epsilons):
        stop("eval_epsilon.py", "--episodes must be at least 1 and every --epsilons in [0, 1].")
    torch.set_num_threads(1)
    try:
        results = {}
        for algo, run_dirs in sorted(trained_runs(args.roots, args.algos).items()):
            scores = {e: [validation_score(r, e, args) for r in run_dirs] for e in args.epsilons}
            results[algo] = {"runs": [str(r) for r in run_dirs], **select(scores)}
    except usage_errors() as error:
        stop("eval_epsilon.py", one_line(error))
    report = {"episodes": args.episodes, "seed_offset": VALIDATION_OFFSET, "results": results}
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
