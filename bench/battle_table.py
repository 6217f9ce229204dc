"""Battle runs against fixed yardsticks and a DQN team: tables 4.2/4.3 and figure 4.6 (prints JSON).

Every battle run below the given directories (e.g. the multirun of
``phalanx train -m env=battle experiment=quick algo=dqn,ddqn,dueling_dqn,dueling_ddqn,ctdt
seed=0,1,2``) is evaluated with ``phalanx evaluate`` (:func:`phalanx.evaluation.evaluate_run`)
against ``random``, ``scripted`` and the ``dqn`` run trained with the same seed (its own blue
team when it learned by self-play: :func:`phalanx.teams.build_frozen`), ``--episodes`` each,
tagged ``vs_random`` / ``vs_scripted`` / ``vs_dqn`` (``eval_<tag>.json``, columns of
``phalanx report``; ``--suffix S`` tags ``vs_randomS`` ..., to keep a second evaluation
beside the first). ``--heatmap`` also writes the visit densities of the ``vs_dqn`` episodes
(figure 4.10). The output holds, per algorithm and opponent, the mean and sample std over seeds
of ``win_rate``, ``alive_ratio`` (phi), ``return`` (per agent), ``team_return`` and ``steps``
(``runs`` lists the per-seed values). ``--reuse`` reads a run's ``eval_<tag>.json`` when it
holds ``--episodes`` episodes instead of playing them again (evaluations are deterministic, so
the numbers are the same), for a table over runs evaluated one by one as they finished.

    python bench/battle_table.py multirun/<date_time> --episodes 50 --heatmap
    python bench/battle_table.py multirun/<date_time> --algos ctdt     # only the ctdt runs
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import torch
from omegaconf import OmegaConf

from phalanx.evaluation import evaluate_run
from phalanx.report import mean_std

FIELDS = ("win_rate", "alive_ratio", "return", "team_return", "steps")
OPPONENTS = ("random", "scripted", "dqn")


def battle_runs(roots: list[Path]) -> dict[tuple[str, int], Path]:
    """``(algo, seed) -> run dir`` of every finished battle run below ``roots``."""
    runs = {}
    for root in roots:
        for summary in sorted(root.rglob("summary.json")):
            run_dir = summary.parent
            saved = OmegaConf.load(run_dir / "config.yaml")
            if saved.env_name == "battle":
                runs[(str(saved.algo_name), int(saved.seed))] = run_dir
    return runs


def summarize(values: list[float]) -> dict:
    """Mean and sample std over seeds (:func:`phalanx.report.mean_std`), and the values."""
    mean, std = mean_std(values)
    return {"mean": round(mean, 4), "std": round(std, 4), "runs": values}


def reused(path: Path, episodes: int) -> dict | None:
    """The fields of an earlier evaluation at ``path`` if it played ``episodes`` episodes."""
    if not path.is_file():
        return None
    fields = json.loads(path.read_text())
    return fields if fields.get("episodes") == episodes else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("roots", nargs="+", type=Path, help="directories holding battle runs")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--opponents", nargs="+", default=list(OPPONENTS), choices=OPPONENTS)
    parser.add_argument("--heatmap", action="store_true", help="visit densities against dqn")
    parser.add_argument("--algos", nargs="*", help="evaluate only these algorithms' runs")
    parser.add_argument(
        "--suffix", default="", help="tags vs_<opponent><suffix>, e.g. 200 beside the 50-episode"
    )
    parser.add_argument(
        "--reuse", action="store_true", help="read eval_<tag>.json files of --episodes episodes"
    )
    args = parser.parse_args()
    torch.set_num_threads(1)
    runs = battle_runs(args.roots)
    if not runs:
        raise SystemExit(f"no finished battle runs below {[str(r) for r in args.roots]}.")
    started = time.perf_counter()
    results: dict[str, dict[str, dict[str, list[float]]]] = {}
    for (algo, seed), run_dir in sorted(runs.items()):
        if args.algos and algo not in args.algos:
            continue
        for opponent in args.opponents:
            if opponent == "dqn":
                if ("dqn", seed) not in runs:
                    continue
                target = str(runs[("dqn", seed)])
            else:
                target = opponent
            tag = f"vs_{opponent}{args.suffix}"
            overrides = [f"opponent={target}", f"episodes={args.episodes}", f"tag={tag}"]
            if args.heatmap and opponent == "dqn":
                overrides.append("heatmap=true")
            fields = reused(run_dir / f"eval_{tag}.json", args.episodes) if args.reuse else None
            fields = fields or evaluate_run(run_dir, overrides)
            per_field = results.setdefault(algo, {}).setdefault(opponent, {})
            for name in FIELDS:
                per_field.setdefault(name, []).append(fields[name])
    report = {
        "episodes": args.episodes,
        "runs": {f"{algo}/seed{seed}": str(path) for (algo, seed), path in sorted(runs.items())},
        "results": {
            algo: {
                opponent: {name: summarize(values) for name, values in per_field.items()}
                for opponent, per_field in per_opponent.items()
            }
            for algo, per_opponent in results.items()
        },
        "wall_time_s": round(time.perf_counter() - started, 1),
    }
    print(json.dumps(report))


if __name__ == "__main__":
    main()
