"""The thesis-style figures of RESULTS.md from a (multi)run directory, for chosen evaluations.

``phalanx report`` draws every evaluation it finds; this draws only the ones named, so a figure
stays readable (not a test; prints the paths written as JSON):

- ``--steps TAG ...``: completion (or living share) against the episode step, one panel per
  evaluation tag, one line per setting with a ±1 std band over seeds (figures 5.9-5.10);
  ``final`` is the final evaluation of training.
- ``--heatmaps STEM ...``: mean visit densities per setting and team of the evaluations with
  that stem (``eval_vs_dqn`` for ``phalanx evaluate ... tag=vs_dqn heatmap=true``; figure 4.10).
- ``--against KEY``: final-evaluation ``--fields`` (default success rate, coverage, return),
  mean and ±1 std over seeds against a config key, one line per algo (figures 5.4-5.6).
- ``--distribution KEY``: histograms of ``--metric`` (default the training episode return)
  logged in the last half of training, pooled over seeds, one per value of KEY (figure 5.7).

``--algos`` keeps only runs of those algos. Several directories pool their runs; a directory
that does not exist or holds no run stops with one sentence (exit code 2).

    python bench/figures.py multirun/ch5 --steps x o house dolphin --out docs/figures/ch5.png
    python bench/figures.py results/radius_none results/fair_none --against env.view_radius \
        --algos mapf_dqn centralized maddpg greedy random --out docs/figures/ch5_radius.png
    python bench/figures.py multirun/battle --heatmaps eval_vs_dqn --out docs/figures/battle.png
    python bench/figures.py multirun/k --against env.view_radius --out docs/figures/k.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from phalanx.cli import stop
from phalanx.report import (
    FINAL_EVALUATION,
    find_runs,
    group_settings,
    late_values,
    plot_against,
    plot_distributions,
    plot_heatmaps,
    plot_steps,
    step_curves,
    visit_maps,
)


def fail(message: str) -> None:
    """Stop with one sentence on stderr and the CLI's usage exit code (bad input)."""
    stop("figures.py", message)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("roots", type=Path, nargs="+", help="run or multirun directories")
    parser.add_argument("--steps", nargs="*", default=[], metavar="TAG")
    parser.add_argument("--heatmaps", nargs="*", default=[], metavar="STEM")
    parser.add_argument("--against", metavar="KEY")
    parser.add_argument("--fields", nargs="+", default=["success_rate", "coverage", "return"])
    parser.add_argument("--distribution", metavar="KEY")
    parser.add_argument("--metric", default="train/episode_return")
    parser.add_argument("--algos", nargs="+", metavar="ALGO")
    parser.add_argument("--out", type=Path, required=True, help="PNG to write")
    args = parser.parse_args()
    modes = [bool(args.steps), bool(args.heatmaps), bool(args.against), bool(args.distribution)]
    if sum(modes) != 1:
        fail("give one of --steps, --heatmaps, --against or --distribution.")
    found = []
    for root in args.roots:
        try:
            found += find_runs(root)
        except ValueError as error:
            fail(str(error))
    runs = [run for run in found if args.algos is None or run.summary["algo"] in args.algos]
    where = ", ".join(str(root) for root in args.roots)
    if not runs:
        fail(f"no runs of algos {args.algos} below {where}.")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    if args.against:
        plot_against(runs, args.against, tuple(args.fields), args.out)
    elif args.distribution:
        groups = late_values(runs, args.distribution, args.metric)
        if not groups:
            fail(f"no run below {where} logged {args.metric!r}.")
        plot_distributions(groups, args.distribution, args.metric, args.out)
    elif args.steps:
        panels = step_curves(group_settings(runs))
        titles = [FINAL_EVALUATION if tag == "final" else f"tag={tag}" for tag in args.steps]
        missing = [title for title in titles if title not in panels]
        if missing:
            fail(f"no per-step curves for {missing}; found {sorted(panels)}.")
        plot_steps({title: panels[title] for title in titles}, args.out)
    else:
        rows = {
            label: maps
            for label, maps in visit_maps(group_settings(runs)).items()
            if any(label.endswith(f"[{stem}]") for stem in args.heatmaps)
        }
        if not rows:
            fail(f"no visit maps with stems {args.heatmaps} below {where}.")
        plot_heatmaps(rows, args.out, title="visit density per team")
    print(json.dumps({"figure": str(args.out)}))


if __name__ == "__main__":
    main()
