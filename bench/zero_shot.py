"""Zero-shot coverage of formation runs on unseen thin and thick shapes (prints JSON; not a test).

Every run directory is evaluated with ``phalanx evaluate`` (:func:`phalanx.evaluation.evaluate_run`)
on each shape at 40x40 with one agent per landmark and 200 steps, and the ``random`` and
``greedy`` yardsticks (and, for reference, the greedy bot with ``reachable_only`` and with the
``search`` assist, the main job's view memory) play the same episodes: for each run they are seeded
like that run's evaluation env (``seed + eval.seed_offset``), so every algorithm meets the same
spawns. Runs are grouped by their ``algo_name`` plus a label of the settings that differ (e.g.
``team_reward``); the output holds per shape the mean and sample std over runs of each group's
coverage (``runs`` lists the per-run values).

    python bench/zero_shot.py runs/a runs/b runs/c
    python bench/zero_shot.py multirun/<date>/* --episodes 8 --thin spiral spiral2 --thick letter_f
    python bench/zero_shot.py runs/a --set assist=explore
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import torch
from omegaconf import OmegaConf
from phalanx.envs.formation import FormationEnv
from phalanx.modules.assist import make_assist

from phalanx.algorithms import ALGOS
from phalanx.config import load
from phalanx.evaluation import evaluate_run, run_episodes
from phalanx.train import zero_shot_tag

THIN = ("spiral", "spiral2")
THICK = ("letter_f", "letter_e")
#: label -> (algo, config values, assist) of the bots that play the same episodes.
YARDSTICKS = {
    "random": ("random", {}, "none"),
    "greedy": ("greedy", {}, "none"),
    "greedy reachable_only=True": ("greedy", {"reachable_only": True}, "none"),
    "greedy + search assist": ("greedy", {"reachable_only": True}, "search"),
}
LABEL_KEYS = ("env.team_reward", "env.history", "env.history_frames", "algo.mode", "algo.recurrent")


def zero_shot_overrides(shape: str, *, size: int, max_steps: int) -> list[str]:
    """``phalanx evaluate`` overrides of one zero-shot shape (one agent per landmark)."""
    return [
        f"env.height={size}",
        f"env.width={size}",
        f"env.shape={shape}",
        "env.n_agents=null",
        "env.n_landmarks=null",
        f"env.max_steps={max_steps}",
    ]


def bench_tag(shape: str, changes: list[str]) -> str:
    """``zs_<shape>`` plus the values of the ``--set`` overrides (``zs_spiral_explore``)."""
    parts = ["zs", shape, *(change.split("=", 1)[-1] for change in changes)]
    return zero_shot_tag("_".join(parts))


def run_label(run_dir: Path) -> tuple[str, int, int]:
    """``(label, seed, eval seed)`` of a run: algorithm plus the settings in ``LABEL_KEYS``."""
    cfg = load(run_dir / "config.yaml")
    parts = [str(OmegaConf.load(run_dir / "config.yaml").algo_name)]
    for key in LABEL_KEYS:
        value = OmegaConf.select(cfg, key)
        if value is not None:
            parts.append(f"{key.split('.')[-1]}={value}")
    return " ".join(parts), int(cfg.seed), int(cfg.seed) + int(cfg.eval.seed_offset)


def yardstick(name: str, shape: str, *, seed: int, args: argparse.Namespace, view: int) -> float:
    """Coverage of the bot ``YARDSTICKS[name]`` on one shape, env seeded with ``seed``."""
    env = FormationEnv(
        num_envs=min(args.episodes, 32),
        height=args.size,
        width=args.size,
        shape=shape,
        view_radius=view,
        max_steps=args.max_steps,
        history=True,
        seed=seed,
    )
    algo, values, assist = YARDSTICKS[name]
    bot = ALGOS[algo](**values).build(env=env, group="team0", seed=seed).policy(explore=False)
    policy = make_assist(bot, kind=assist, env=env, group="team0")
    fields, _ = run_episodes(env, policy, args.episodes, max_steps=args.max_steps)
    return fields["coverage"]


def summarize(values: list[float]) -> dict:
    std = statistics.stdev(values) if len(values) > 1 else 0.0
    return {"mean": round(statistics.fmean(values), 4), "std": round(std, 4), "runs": values}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="*", type=Path, help="formation run directories")
    parser.add_argument("--thin", nargs="+", default=list(THIN))
    parser.add_argument("--thick", nargs="+", default=list(THICK))
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--size", type=int, default=40)
    parser.add_argument("--max-steps", type=int, default=200)
    parser.add_argument(
        "--seeds", type=int, nargs="*", default=[0, 1, 2], help="training seeds (no runs given)"
    )
    parser.add_argument("--no-yardsticks", action="store_true")
    parser.add_argument(
        "--set",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="extra phalanx evaluate overrides, e.g. assist=explore",
    )
    args = parser.parse_args()
    torch.set_num_threads(1)
    shapes = [*args.thin, *args.thick]
    results: dict[str, dict[str, list[float]]] = {}
    eval_seeds: set[int] = set()
    view = 3
    started = time.perf_counter()
    for run_dir in args.runs:
        label, _, eval_seed = run_label(run_dir)
        label = " ".join([label, *args.set])
        eval_seeds.add(eval_seed)
        view = int(load(run_dir / "config.yaml").env.view_radius)
        for shape in shapes:
            overrides = zero_shot_overrides(shape, size=args.size, max_steps=args.max_steps)
            overrides += [*args.set, f"episodes={args.episodes}"]
            overrides.append(f"tag={bench_tag(shape, args.set)}")
            fields = evaluate_run(run_dir, overrides)
            results.setdefault(label, {}).setdefault(shape, []).append(fields["coverage"])
    if not args.no_yardsticks:
        seeds = sorted(eval_seeds) or [seed + 10_000 for seed in args.seeds]
        for name in YARDSTICKS:
            for shape in shapes:
                results.setdefault(name, {})[shape] = [
                    yardstick(name, shape, seed=seed, args=args, view=view) for seed in seeds
                ]
    report = {
        "size": args.size,
        "max_steps": args.max_steps,
        "episodes": args.episodes,
        "thin": args.thin,
        "thick": args.thick,
        "landmarks": {
            shape: int(
                FormationEnv(
                    num_envs=1,
                    height=args.size,
                    width=args.size,
                    shape=shape,
                    view_radius=view,
                    max_steps=1,
                ).n_landmarks
            )
            for shape in shapes
        },  # fmt: skip
        "coverage": {
            label: {shape: summarize(values) for shape, values in per_shape.items()}
            for label, per_shape in results.items()
        },
        "wall_time_s": round(time.perf_counter() - started, 1),
    }
    print(json.dumps(report))


if __name__ == "__main__":
    main()
