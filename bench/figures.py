"""The thesis-style figures of RESULTS.md from a (multi)run directory, for chosen evaluations.

``phalanx report`` draws every evaluation it finds; this draws only the ones named, so a figure
stays readable (not a test; prints the paths written as JSON):

- ``--steps TAG ...``: completion (or living share) against the episode step, one panel per
  evaluation tag, one line per setting with a ±1 std band over seeds (figures 5.9-5.10);
  ``final`` is the final evaluation of training.
- ``--heatmaps STEM ...``: mean visit densities per setting and team of the evaluations with
  that stem (``eval_vs_dqn`` for ``phalanx evaluate ... tag=vs_dqn heatmap=true``; figure 4.10).

    python bench/figures.py multirun/ch5 --steps x o house dolphin --out docs/figures/ch5.png
    python bench/figures.py multirun/battle --heatmaps eval_vs_dqn --out docs/figures/battle.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from phalanx.report import (
    FINAL_EVALUATION,
    find_runs,
    group_settings,
    plot_heatmaps,
    plot_steps,
    step_curves,
    visit_maps,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path, help="a run or multirun directory")
    parser.add_argument("--steps", nargs="*", default=[], metavar="TAG")
    parser.add_argument("--heatmaps", nargs="*", default=[], metavar="STEM")
    parser.add_argument("--out", type=Path, required=True, help="PNG to write")
    args = parser.parse_args()
    if bool(args.steps) == bool(args.heatmaps):
        raise SystemExit("give either --steps or --heatmaps.")
    settings = group_settings(find_runs(args.root))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    if args.steps:
        panels = step_curves(settings)
        titles = [FINAL_EVALUATION if tag == "final" else f"tag={tag}" for tag in args.steps]
        missing = [title for title in titles if title not in panels]
        if missing:
            raise SystemExit(f"no per-step curves for {missing}; found {sorted(panels)}.")
        plot_steps({title: panels[title] for title in titles}, args.out)
    else:
        rows = {
            label: maps
            for label, maps in visit_maps(settings).items()
            if any(label.endswith(f"[{stem}]") for stem in args.heatmaps)
        }
        if not rows:
            raise SystemExit(f"no visit maps with stems {args.heatmaps} below {args.root}.")
        plot_heatmaps(rows, args.out, title="visit density per team")
    print(json.dumps({"figure": str(args.out)}))


if __name__ == "__main__":
    main()
