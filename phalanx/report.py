"""``phalanx report <dir>``: a markdown table over seeds and plots with seed bands.

``<dir>`` is one run directory or any directory above runs (a Hydra multirun directory): every
folder below it holding a ``summary.json`` is a run. Runs are grouped into settings: same env,
same algo, and the same values of the config keys that vary between runs of that env and algo
(seed and bookkeeping keys excepted), so ``-m seed=0,1,2 env.view_radius=2,4`` gives two rows
per algorithm. Each row shows, for every final-evaluation field, ``mean ± std`` over the seeds
(std: sample standard deviation, n - 1 in the denominator; 0 for a single seed), and the main
field of every tagged evaluation (``phalanx evaluate <run> tag=x ...`` -> ``eval_x.json`` ->
column ``x: coverage``).

Writes ``<dir>/report.md`` (the table), ``<dir>/report.png`` (the main evaluation metric and
the training return against frames, mean and ±1 std band over seeds per setting) and
``<dir>/marl_eval.json``: the evaluations in the JSON layout of InstaDeep's marl-eval (the one
BenchMARL exports), ``{env: {task: {algo: {"run_<seed>": {"step_<i>": {"step_count": frames,
<metric>: [value]}, "absolute_metrics": {<metric>: [value]}}}}}}``, with the task named by the
setting's varying keys (``default`` when none) and one value per evaluation (its mean over
episodes).
"""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import OmegaConf

from phalanx.outputs import curve, read_metrics

#: config keys that never make two runs different settings.
IGNORED_KEYS = (
    "seed",
    "resume",
    "threads",
    "device",
    "logger.",
    "train.progress",
    "train.checkpoint_every",
    "train.stop_after_iterations",
    "eval.gif",
)
#: evaluation fields shown, in this order, when present.
FIELDS = ("coverage", "success_rate", "win_rate", "alive_ratio", "return", "steps")
#: the field a tagged evaluation shows (the first present).
MAIN_FIELDS = ("coverage", "win_rate", "return")
PLOTTED = (
    ("eval/coverage", "eval/win_rate", "eval/return"),
    ("train/episode_return", "train/reward"),
)


@dataclass
class Run:
    """One run directory: its summary, flattened config and metrics rows."""

    path: Path
    summary: dict[str, Any]
    config: dict[str, Any]
    metrics: list[dict[str, float]] = field(default_factory=list)
    tagged: dict[str, dict[str, float]] = field(default_factory=dict)
    """Tag -> fields of ``eval_<tag>.json`` (``phalanx evaluate ... tag=<tag>``)."""


@dataclass
class Report:
    """What :func:`report` found: ``rows`` (one per setting), the ``table`` and the files."""

    rows: list[dict[str, Any]]
    table: str
    files: dict[str, Path]


def _flatten(node: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(node, dict):
        out: dict[str, Any] = {}
        for key, value in node.items():
            out.update(_flatten(value, f"{prefix}{key}."))
        return out
    return {prefix.rstrip("."): node if not isinstance(node, list) else tuple(node)}


def find_runs(root: str | Path) -> list[Run]:
    """Every run (a folder with ``summary.json``) at or below ``root``."""
    root = Path(root)
    if not root.is_dir():
        raise ValueError(f"report directory {str(root)!r} does not exist.")
    runs = []
    for summary_path in sorted(root.rglob("summary.json")):
        run_dir = summary_path.parent
        config_path = run_dir / "config.yaml"
        config = (
            OmegaConf.to_container(OmegaConf.load(config_path)) if config_path.is_file() else {}
        )
        runs.append(
            Run(
                path=run_dir,
                summary=json.loads(summary_path.read_text()),
                config=_flatten(config),
                metrics=read_metrics(run_dir / "metrics.csv"),
                tagged={
                    path.stem.removeprefix("eval_"): json.loads(path.read_text())
                    for path in sorted(run_dir.glob("eval_*.json"))
                },
            )
        )
    if not runs:
        raise ValueError(f"no run (a folder with summary.json) found under {str(root)!r}.")
    return runs


def _ignored(key: str) -> bool:
    return any(key == name or key.startswith(name) for name in IGNORED_KEYS if name)


def group_settings(runs: list[Run]) -> dict[str, list[Run]]:
    """Setting label -> its runs (see the module docstring)."""
    by_pair: dict[tuple[str, str], list[Run]] = defaultdict(list)
    for run in runs:
        by_pair[(run.summary["env"], run.summary["algo"])].append(run)
    settings: dict[str, list[Run]] = {}
    for (env, algo), pair_runs in by_pair.items():
        keys = sorted({key for run in pair_runs for key in run.config})
        varying = [
            key
            for key in keys
            if not _ignored(key) and len({repr(run.config.get(key)) for run in pair_runs}) > 1
        ]
        for run in pair_runs:
            details = ", ".join(f"{key}={run.config.get(key)}" for key in varying)
            label = f"{env} / {algo}" + (f" ({details})" if details else "")
            settings.setdefault(label, []).append(run)
    return settings


def mean_std(values: list[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for one value)."""
    array = np.asarray(values, dtype=np.float64)
    std = float(array.std(ddof=1)) if array.size > 1 else 0.0
    return float(array.mean()), std


def _cell(stats: tuple[float, float] | None) -> str:
    if stats is None:
        return "-"
    mean, std = stats
    return f"{mean:.3f} ± {std:.3f}"


def summarize_settings(settings: dict[str, list[Run]]) -> list[dict[str, Any]]:
    """One row per setting: seeds, frames, wall time and every eval field's (mean, std)."""
    rows = []
    for label, runs in settings.items():
        row: dict[str, Any] = {"setting": label, "seeds": len(runs)}
        row["frames"] = mean_std([run.summary["frames"] for run in runs])
        row["wall_time_s"] = mean_std([run.summary["wall_time_s"] for run in runs])
        for name in FIELDS:
            values = [run.summary["eval"][name] for run in runs if name in run.summary["eval"]]
            if values:
                row[name] = mean_std(values)
        for tag in sorted({tag for run in runs for tag in run.tagged}):
            fields = [run.tagged[tag] for run in runs if tag in run.tagged]
            main = next((name for name in MAIN_FIELDS if name in fields[0]), "return")
            row[f"{tag}: {main}"] = mean_std([entry[main] for entry in fields])
        rows.append(row)
    return rows


def markdown_table(rows: list[dict[str, Any]]) -> str:
    """The rows as a markdown table (fields no row has are left out)."""
    fields = [name for name in FIELDS if any(name in row for row in rows)]
    fields += sorted({name for row in rows for name in row if ": " in name})
    header = ["setting", "seeds", "frames", "wall time (s)", *fields]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        cells = [row["setting"], str(row["seeds"]), f"{row['frames'][0]:.0f}"]
        cells.append(f"{row['wall_time_s'][0]:.0f} ± {row['wall_time_s'][1]:.0f}")
        cells += [_cell(row.get(name)) for name in fields]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _band(runs: list[Run], names: tuple[str, ...]):
    curves = [curve(run.metrics, names) for run in runs]
    curves = [found for found in curves if found is not None]
    if not curves:
        return None
    length = min(len(found[1]) for found in curves)
    frames = np.asarray(curves[0][1][:length])
    values = np.asarray([found[2][:length] for found in curves])
    return curves[0][0], frames, values.mean(0), values.std(0)


def plot_settings(settings: dict[str, list[Run]], path: Path) -> Path:
    """``report.png``: per setting, mean curve and ±1 std band over seeds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, len(PLOTTED), figsize=(6 * len(PLOTTED), 4))
    for axis, names in zip(axes, PLOTTED, strict=False):
        titles = set()
        for label, runs in settings.items():
            band = _band(runs, names)
            if band is None:
                continue
            name, frames, mean, std = band
            titles.add(name)
            axis.plot(frames, mean, label=label)
            axis.fill_between(frames, mean - std, mean + std, alpha=0.2)
        axis.set_title(", ".join(sorted(titles)) or f"{names[0]} (not logged)")
        axis.set_xlabel("frames")
        axis.grid(alpha=0.3)
        if titles:
            axis.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path


def _task_name(label: str) -> str:
    return label.split(" (", 1)[1].rstrip(")") if " (" in label else "default"


def marl_eval_data(settings: dict[str, list[Run]]) -> dict[str, Any]:
    """The runs' evaluations in marl-eval's layout (see the module docstring)."""
    data: dict[str, Any] = {}
    for label, runs in settings.items():
        for run in runs:
            env, algo = run.summary["env"], run.summary["algo"]
            task = data.setdefault(env, {}).setdefault(_task_name(label), {})
            steps = [row for row in run.metrics if any(k.startswith("eval/") for k in row)]
            entry = {
                f"step_{index}": {
                    "step_count": int(row["frames"]),
                    **{
                        name.removeprefix("eval/"): [value]
                        for name, value in row.items()
                        if name.startswith("eval/") and not name.endswith("_std")
                    },
                }
                for index, row in enumerate(steps)
            }
            entry["absolute_metrics"] = {
                name: [value]
                for name, value in run.summary["eval"].items()
                if not name.endswith("_std")
            }
            task.setdefault(algo, {})[f"run_{run.summary['seed']}"] = entry
    return data


def report(root: str | Path) -> Report:
    """Build the report of every run under ``root``; writes ``report.md`` and ``report.png``."""
    root = Path(root)
    settings = group_settings(find_runs(root))
    rows = summarize_settings(settings)
    table = markdown_table(rows)
    files = {
        "table": root / "report.md",
        "plot": root / "report.png",
        "marl_eval": root / "marl_eval.json",
    }
    files["table"].write_text(table + "\n")
    plot_settings(settings, files["plot"])
    files["marl_eval"].write_text(json.dumps(marl_eval_data(settings), indent=1) + "\n")
    return Report(rows=rows, table=table, files=files)
