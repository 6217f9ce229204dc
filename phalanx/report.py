"""``phalanx report <dir>``: a markdown table over seeds and plots with seed bands.

``<dir>`` is one run directory or any directory above runs (a Hydra multirun directory): every
folder below it holding a ``summary.json`` is a run. Runs are grouped into settings: same env,
same algo, and the same values of the config keys that vary between runs of that env and algo
(seed and bookkeeping keys excepted; a key missing from an older run's config differs from
nothing), so ``-m seed=0,1,2 env.view_radius=2,4`` gives two rows per algorithm. Each row
shows, for every final-evaluation field, ``mean ± std`` over the seeds (std: sample standard
deviation, n - 1 in the denominator; 0 for a single seed), and the main field of every tagged
evaluation (``phalanx evaluate <run> tag=x ...`` -> ``eval_x.json`` ->
column ``x: coverage``). List-valued fields (the per-step curves) are not table cells.

Writes ``<dir>/report.md`` (the table), ``<dir>/report.png`` (the main evaluation metric and
the training return against frames, mean and ±1 std band over seeds per setting), and, when the
runs recorded them:

- ``<dir>/report_steps.png`` (thesis figures 5.9-5.10): one panel per evaluation (the final one
  of ``summary.json`` when it has a curve, then every tag), one line per setting: the per-step
  curve ``coverage_by_step`` (completion) or ``alive_by_step`` (alive fraction of the scored
  team) against the episode step, mean and ±1 sample std band over seeds; every curve runs to
  the longest of its panel, a shorter one holding its last value (its episodes had all ended);
- ``<dir>/report_heatmaps.png`` (thesis figure 4.10): from the runs' ``<stem>_visits.npz``
  (``phalanx evaluate ... heatmap=true``), one row per setting and evaluation, one column per
  group: the visit density averaged over seeds;

and ``<dir>/marl_eval.json`` and ``<dir>/marl_eval_final.json``: the evaluations in the JSON
layout of InstaDeep's marl-eval (the one BenchMARL exports), ``{env: {task: {algo: {"run_<seed>":
{"step_<i>": {"step_count": frames, <metric>: [value]}, "absolute_metrics": {<metric>:
[value]}}}}}}``, with the task named by the setting's varying keys (``default`` when none) and
one value per evaluation (its mean over episodes): the training-time evaluations, and the final
ones with one task per tagged evaluation (``default:x``), as marl-eval's own
``data_process_pipeline`` and ``create_matrices_for_rliable`` read them (:func:`marl_eval_data`).

Above the table, ``report.md`` flags every env whose algorithms ran with different values of a
key that is neither the algorithm's own (``algo.*``) nor swept on purpose (varying within one
algorithm's runs): a different ``assist``, frame budget, env size or reward makes those rows no
like-for-like comparison (:func:`unequal_settings`).
"""

from __future__ import annotations

import functools
import json
import shlex
import shutil
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from omegaconf import OmegaConf

from phalanx.config import assist_from_algo, assist_override
from phalanx.outputs import curve, read_metrics

#: config keys that never make two runs different settings (``eval.zero_shot``: which test
#: shapes a run played after training, which its columns show, not how it trained).
IGNORED_KEYS = (
    "seed",
    "resume",
    "threads",
    "device",
    "logger.",
    "train.progress",
    "train.overwrite",
    "train.checkpoint_every",
    "train.stop_after_iterations",
    "train.final_replay",
    "eval.gif",
    "eval.zero_shot",
)
#: evaluation fields shown, in this order, when present.
FIELDS = ("coverage", "success_rate", "win_rate", "alive_ratio", "return", "steps")
#: the field a tagged evaluation shows (the first present).
MAIN_FIELDS = ("coverage", "win_rate", "return")
PLOTTED = (
    ("eval/coverage", "eval/win_rate", "eval/return"),
    ("train/episode_return", "train/reward"),
)
#: per-step curves of an evaluation (the first present is drawn) and their y-axis labels.
STEP_CURVES = {
    "coverage_by_step": "completion (landmark coverage)",
    "alive_by_step": "alive fraction of the scored team",
}
#: panel title of the final evaluation (``summary.json``); tags are titled ``tag=<name>``.
FINAL_EVALUATION = "final evaluation"


@dataclass
class RunRecord:
    """One run directory: its summary, flattened config and metrics rows."""

    path: Path
    summary: dict[str, Any]
    config: dict[str, Any]
    metrics: list[dict[str, float]] = field(default_factory=list)
    tagged: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Tag -> fields of ``eval_<tag>.json`` (``phalanx evaluate ... tag=<tag>``)."""
    visits: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    """Evaluation stem (``eval``, ``eval_<tag>``) -> group -> ``[H, W]`` visit density."""


@dataclass
class Report:
    """What :func:`report` found: ``rows`` (one per setting), the ``table`` and the files."""

    rows: list[dict[str, Any]]
    table: str
    files: dict[str, Path]
    warnings: list[str] = field(default_factory=list)
    """:func:`unequal_settings` of the runs (also at the top of ``report.md``)."""


def _flatten(node: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(node, dict):
        out: dict[str, Any] = {}
        for key, value in node.items():
            out.update(_flatten(value, f"{prefix}{key}."))
        return out
    return {prefix.rstrip("."): node if not isinstance(node, list) else tuple(node)}


def schema_defaults(env_name: str | None, algo_name: str | None) -> dict[str, Any]:
    """The flattened values (``env.*``, ``algo.*``) of the env's and the algorithm's own YAML
    configs over their schemas, and the defaults of ``collector.*``, ``train.*`` and
    ``eval.*``: what a run made before a key existed ran with (a key is added with the default
    that keeps the earlier behaviour). Without the env's or the algorithm's entry for a name
    that is not registered. Read once per pair (a report reads hundreds of runs)."""
    return dict(_schema_defaults(env_name, algo_name))


@functools.cache
def _schema_defaults(env_name: str | None, algo_name: str | None) -> dict[str, Any]:
    from phalanx.algorithms import ALGOS
    from phalanx.config import CONFIG_DIR, CollectionConfig, EvalConfig, TrainConfig
    from phalanx.envs.configs import ENVS

    defaults: dict[str, Any] = {}
    schemas = {"collector": CollectionConfig, "train": TrainConfig, "eval": EvalConfig}
    for section, schema in schemas.items():
        defaults.update(_flatten({section: OmegaConf.to_container(OmegaConf.structured(schema))}))
    for section, registry, name in (("env", ENVS, env_name), ("algo", ALGOS, algo_name)):
        path = CONFIG_DIR / section / f"{name}.yaml"
        if name not in registry or not path.is_file():
            continue
        values = OmegaConf.load(path)
        values.pop("defaults", None)
        merged = OmegaConf.merge(OmegaConf.structured(registry[name]), values)
        defaults.update(_flatten({section: OmegaConf.to_container(merged)}))
    return defaults


def run_dirs(root: str | Path) -> list[Path]:
    """Every run folder (one holding ``summary.json``) at or below ``root``, sorted."""
    root = Path(root)
    if not root.is_dir():
        raise ValueError(f"report directory {str(root)!r} does not exist.")
    found = [summary_path.parent for summary_path in sorted(root.rglob("summary.json"))]
    if not found:
        raise ValueError(f"no run (a folder with summary.json) found under {str(root)!r}.")
    return found


def find_runs(root: str | Path) -> list[RunRecord]:
    """Every run (a folder with ``summary.json``) at or below ``root``."""
    runs = []
    for run_dir in run_dirs(root):
        summary_path = run_dir / "summary.json"
        config_path = run_dir / "config.yaml"
        config = (
            OmegaConf.to_container(OmegaConf.load(config_path)) if config_path.is_file() else {}
        )
        config = assist_from_algo(config) if "algo" in config else config
        flat = _flatten(config)
        if flat:  # keys added since the run was made: the value it ran with
            defaults = schema_defaults(config.get("env_name"), config.get("algo_name"))
            flat = {**{k: v for k, v in defaults.items() if k not in flat}, **flat}
        runs.append(
            RunRecord(
                path=run_dir,
                summary=json.loads(summary_path.read_text()),
                config=flat,
                metrics=read_metrics(run_dir / "metrics.csv"),
                tagged={
                    path.stem.removeprefix("eval_"): json.loads(path.read_text())
                    for path in sorted(run_dir.glob("eval_*.json"))
                },
                visits={
                    path.name.removesuffix("_visits.npz"): _read_npz(path)
                    for path in sorted(run_dir.glob("*_visits.npz"))
                },
            )
        )
    return runs


#: the files of a run that :func:`find_runs` reads (and Hydra's record of the command line).
RUN_FILES = (
    "summary.json",
    "config.yaml",
    "metrics.csv",
    "eval_*.json",
    "*_visits.npz",
    ".hydra/overrides.yaml",
)


def archive_runs(root: str | Path, dest: str | Path) -> list[Path]:
    """Copy the :data:`RUN_FILES` of every run at or below ``root`` to ``dest``, at the same
    relative paths, and return the archived run folders.

    The copies are enough for :func:`report` and ``bench/figures.py`` to redraw every table
    and figure once the run folders (with their checkpoints, replay memory included, and GIFs)
    are gone; ``phalanx evaluate`` needs the checkpoint, so it cannot use them.
    """
    root, dest = Path(root).resolve(), Path(dest).resolve()
    runs = run_dirs(root)
    if dest == root or root in dest.parents:
        raise ValueError(f"archive directory {str(dest)!r} lies inside {str(root)!r}.")
    archived = []
    for run_dir in runs:
        target = dest / run_dir.relative_to(root)
        for pattern in RUN_FILES:
            for path in sorted(run_dir.glob(pattern)):
                copy = target / path.relative_to(run_dir)
                copy.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(path, copy)
        archived.append(target)
    return archived


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    with np.load(path) as archive:
        return {name: archive[name] for name in archive.files}


def _ignored(key: str) -> bool:
    return any(key == name or key.startswith(name) for name in IGNORED_KEYS if name)


def varying_keys(runs: list[RunRecord]) -> list[str]:
    """The config keys (seed and bookkeeping keys excepted) whose values differ between
    ``runs``, sorted. A key missing from a run's config (made before the key existed, with the
    behaviour of its default) agrees with every value: only the runs that hold it can differ."""
    keys = sorted({key for run in runs for key in run.config})
    return [
        key
        for key in keys
        if not _ignored(key)
        and len({repr(run.config[key]) for run in runs if key in run.config}) > 1
    ]


def group_settings(runs: list[RunRecord]) -> dict[str, list[RunRecord]]:
    """Setting label -> its runs (see the module docstring)."""
    by_pair: dict[tuple[str, str], list[RunRecord]] = defaultdict(list)
    for run in runs:
        by_pair[(run.summary["env"], run.summary["algo"])].append(run)
    settings: dict[str, list[RunRecord]] = {}
    for (env, algo), pair_runs in by_pair.items():
        varying = varying_keys(pair_runs)
        for run in pair_runs:
            details = ", ".join(f"{key}={run.config.get(key)}" for key in varying)
            label = f"{env} / {algo}" + (f" ({details})" if details else "")
            settings.setdefault(label, []).append(run)
    return settings


def unequal_settings(runs: list[RunRecord], shown: Sequence[str] = ()) -> list[str]:
    """One sentence per env whose methods (its algorithms) ran with different values of a key
    that is not the algorithm's own (``algo.*``), not swept on purpose (a key counts as swept
    when it varies among the runs of one algorithm) and not ``shown`` (a column of the table,
    so the rows tell it): different assists, budgets, env sizes or rewards make the rows of
    that env no like-for-like comparison."""
    warnings = []
    by_env: dict[str, list[RunRecord]] = defaultdict(list)
    for run in runs:
        by_env[run.summary["env"]].append(run)
    for env, env_runs in sorted(by_env.items()):
        by_algo: dict[str, list[RunRecord]] = defaultdict(list)
        for run in env_runs:
            by_algo[run.summary["algo"]].append(run)
        if len(by_algo) < 2:
            continue
        swept = {key for algo_runs in by_algo.values() for key in varying_keys(algo_runs)}
        for key in varying_keys(env_runs):
            if key.startswith("algo.") or key in ("algo_name", "env_name", *swept, *shown):
                continue
            values = {
                algo: repr(algo_runs[0].config[key])
                for algo, algo_runs in sorted(by_algo.items())
                if key in algo_runs[0].config
                and not (key.startswith(TRAINING_KEYS) and not any(map(_trained, algo_runs)))
            }
            if len(set(values.values())) < 2:
                continue  # they differ only for a bot, which does not train
            listed = "; ".join(f"{algo}: {value}" for algo, value in values.items())
            warnings.append(
                f"{env}: the methods ran with different {key} ({listed}), so their rows are "
                "not a like-for-like comparison."
            )
        warnings += unequal_replay(env, by_algo)
    return warnings


#: keys of how a learner trains, which a bot (no frames collected) does not use.
TRAINING_KEYS = ("train.", "collector.")


def _trained(run: RunRecord) -> bool:
    return run.summary.get("frames", 0) > 0


#: methods whose replay ratios differ by more than this factor are flagged.
REPLAY_TOLERANCE = 1.1


def replay_ratio(run: RunRecord) -> float | None:
    """The run's last logged ``train/replay_ratio`` (agent transitions drawn per agent
    transition collected; the first trained group's with several), ``None`` if not logged."""
    for row in reversed(run.metrics):
        names = sorted(name for name in row if name.endswith("replay_ratio"))
        if names:
            return float(row[names[0]])
    return None


def unequal_replay(env: str, by_algo: dict[str, list[RunRecord]]) -> list[str]:
    """One sentence when the learners of ``env`` replayed their memories at ratios more than
    :data:`REPLAY_TOLERANCE` apart (mean over each algorithm's runs; bots have none)."""
    ratios = {}
    for algo, algo_runs in sorted(by_algo.items()):
        known = [ratio for ratio in map(replay_ratio, algo_runs) if ratio is not None]
        if known:
            ratios[algo] = sum(known) / len(known)
    if len(ratios) < 2 or max(ratios.values()) <= REPLAY_TOLERANCE * min(ratios.values()):
        return []
    listed = "; ".join(f"{algo}: {ratio:.3g}" for algo, ratio in ratios.items())
    return [
        f"{env}: the methods replayed different numbers of agent transitions per collected one "
        f"(train/replay_ratio {listed}), so their rows are not a like-for-like comparison."
    ]


def sample_std(values: np.ndarray) -> np.ndarray:
    """Sample standard deviation over the first axis (seeds); 0 for one row."""
    return values.std(0, ddof=1) if len(values) > 1 else np.zeros(values.shape[1:])


def mean_std(values: list[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for one value)."""
    array = np.asarray(values, dtype=np.float64)
    return float(array.mean()), float(sample_std(array))


def _cell(stats: tuple[float, float] | None) -> str:
    if stats is None:
        return "-"
    mean, std = stats
    return f"{mean:.3f} ± {std:.3f}"


def summarize_settings(settings: dict[str, list[RunRecord]]) -> list[dict[str, Any]]:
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


def _band(runs: list[RunRecord], names: tuple[str, ...]):
    curves = [curve(run.metrics, names) for run in runs]
    curves = [found for found in curves if found is not None]
    if not curves:
        return None
    length = min(len(found[1]) for found in curves)
    frames = np.asarray(curves[0][1][:length])
    values = np.asarray([found[2][:length] for found in curves])
    return curves[0][0], frames, values.mean(0), sample_std(values)


def _pyplot():
    """matplotlib's pyplot on the file-only Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_settings(settings: dict[str, list[RunRecord]], path: Path) -> Path:
    """``report.png``: per setting, mean curve and ±1 std band over seeds."""
    plt = _pyplot()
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


def step_band(
    curves: list[list[float]], length: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Steps ``1..T``, mean and sample std (0 for one curve) over per-seed per-step curves,
    each padded with its last value to ``T``: ``length``, by default the longest curve's."""
    length = max(len(values) for values in curves) if length is None else length
    padded = np.asarray(
        [list(values) + [values[-1]] * (length - len(values)) for values in curves],
        dtype=np.float64,
    )
    return np.arange(1, length + 1), padded.mean(0), sample_std(padded)


def step_curves(settings: dict[str, list[RunRecord]]) -> dict[str, dict[str, tuple[str, list]]]:
    """Panel title -> setting label -> ``(curve name, one curve per seed)``, for every
    evaluation with a per-step curve (the final one first, then the tags in order)."""
    panels: dict[str, dict[str, tuple[str, list]]] = {}
    for label, runs in settings.items():
        for run in runs:
            evaluations = {FINAL_EVALUATION: run.summary["eval"]}
            evaluations.update({f"tag={tag}": fields for tag, fields in run.tagged.items()})
            for title, fields in evaluations.items():
                name = next((name for name in STEP_CURVES if name in fields), None)
                if name is not None:
                    panel = panels.setdefault(title, {})
                    panel.setdefault(label, (name, []))[1].append(fields[name])
    order = sorted(panels, key=lambda title: (title != FINAL_EVALUATION, title))
    return {title: panels[title] for title in order}


def plot_steps(panels: dict[str, dict[str, tuple[str, list]]], path: Path) -> Path:
    """``report_steps.png``: the panels of :func:`step_curves`, mean and ±1 std band; every
    line of a panel runs to the panel's longest curve (shorter ones hold their last value)."""
    plt = _pyplot()
    from matplotlib.ticker import MaxNLocator

    columns = min(len(panels), 3)
    rows = -(-len(panels) // columns)
    figure, axes = plt.subplots(
        rows, columns, figsize=(6 * columns, 4 * rows), squeeze=False, layout="constrained"
    )
    for axis, (title, lines) in zip(axes.flat, panels.items(), strict=False):
        longest = max(len(curve) for _, curves in lines.values() for curve in curves)
        for label, (_, curves) in lines.items():
            steps, mean, std = step_band(curves, longest)
            seeds = f"{len(curves)} seed" + ("s" if len(curves) > 1 else "")
            axis.plot(steps, mean, label=f"{label} ({seeds})")
            axis.fill_between(steps, mean - std, mean + std, alpha=0.2)
        names = dict.fromkeys(name for name, _ in lines.values())
        axis.set_ylabel(" / ".join(STEP_CURVES[name] for name in names))
        axis.set_title(title)
        axis.set_xlabel("episode step")
        axis.xaxis.set_major_locator(MaxNLocator(integer=True))
        axis.set_ylim(-0.02, None if "alive_by_step" in names else 1.02)
        axis.grid(alpha=0.3)
        axis.legend(fontsize=7)
    for axis in axes.flat[len(panels) :]:
        axis.axis("off")
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path


def visit_maps(settings: dict[str, list[RunRecord]]) -> dict[str, dict[str, np.ndarray]]:
    """Row label (setting and evaluation stem) -> group -> visit density averaged over the
    seeds that recorded it."""
    rows: dict[str, dict[str, np.ndarray]] = {}
    for label, runs in settings.items():
        for stem in sorted({stem for run in runs for stem in run.visits}):
            maps = [run.visits[stem] for run in runs if stem in run.visits]
            groups = dict.fromkeys(group for entry in maps for group in entry)
            row = f"{label} [{stem}]"
            rows[row] = {
                group: _mean_map([entry[group] for entry in maps if group in entry], row)
                for group in groups
            }
    return rows


def _mean_map(maps: list[np.ndarray], row: str) -> np.ndarray:
    if len({grid.shape for grid in maps}) > 1:
        shapes = sorted({grid.shape for grid in maps})
        raise ValueError(f"visit maps of {row} have different grid sizes {shapes}.")
    return np.mean(maps, axis=0)


def plot_heatmaps(rows: dict[str, dict[str, np.ndarray]], path: Path, *, title: str) -> Path:
    """One row of panels per entry of ``rows`` (label -> group -> ``[H, W]`` density), one
    column per group, each with its own color scale; panels are titled label and group (group
    alone for an empty label)."""
    plt = _pyplot()
    from matplotlib.ticker import MaxNLocator

    groups = list(dict.fromkeys(group for maps in rows.values() for group in maps))
    figure, axes = plt.subplots(
        len(rows),
        len(groups),
        figsize=(max(5.5 * len(groups), 6), 4 * len(rows)),
        squeeze=False,
        layout="constrained",
    )
    for axis_row, (label, maps) in zip(axes, rows.items(), strict=True):
        for axis, group in zip(axis_row, groups, strict=True):
            if group not in maps:
                axis.axis("off")
                continue
            image = axis.imshow(maps[group], cmap="inferno", interpolation="nearest")
            figure.colorbar(image, ax=axis, fraction=0.046, pad=0.04, label="visit density")
            axis.set_title(f"{label}\n{group}" if label else group, fontsize=9)
            axis.set_xlabel("column")
            axis.set_ylabel("row")
            axis.xaxis.set_major_locator(MaxNLocator(integer=True))
            axis.yaxis.set_major_locator(MaxNLocator(integer=True))
    figure.suptitle(title)
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path


def against(
    runs: list[RunRecord], key: str, name: str
) -> dict[str, tuple[list, np.ndarray, np.ndarray]]:
    """Algo -> ``(values of config key, mean, sample std)`` over seeds of the final-evaluation
    field ``name`` (thesis figures 5.4-5.6: success and reward against k or the team count);
    runs without the field are left out."""
    points: dict[str, dict[Any, list[float]]] = defaultdict(lambda: defaultdict(list))
    for run in runs:
        if key not in run.config:
            raise ValueError(f"run {str(run.path)!r} has no config key {key!r}.")
        if name in run.summary["eval"]:
            points[run.summary["algo"]][run.config[key]].append(run.summary["eval"][name])
    lines = {}
    for algo, by_value in points.items():
        values = sorted(by_value)
        stats = [mean_std(by_value[value]) for value in values]
        lines[algo] = (values, np.array([m for m, _ in stats]), np.array([s for _, s in stats]))
    return lines


def plot_against(runs: list[RunRecord], key: str, names: tuple[str, ...], path: Path) -> Path:
    """One panel per field of ``names``: mean and ±1 sample std (error bars) over seeds against
    the config ``key``, one line per algo."""
    plt = _pyplot()
    figure, axes = plt.subplots(
        1, len(names), figsize=(5.5 * len(names), 4), squeeze=False, layout="constrained"
    )
    for axis, name in zip(axes.flat, names, strict=True):
        for algo, (values, mean, std) in sorted(against(runs, key, name).items()):
            axis.errorbar(values, mean, yerr=std, marker="o", capsize=3, label=algo)
        axis.set_xlabel(key)
        axis.set_ylabel(name)
        axis.set_xticks(sorted({run.config[key] for run in runs}))
        axis.grid(alpha=0.3)
        axis.legend(fontsize=7)
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path


def late_values(
    runs: list[RunRecord], key: str, name: str, share: float = 0.5
) -> dict[Any, np.ndarray]:
    """Config value of ``key`` -> every logged value of metric ``name`` in the last ``share``
    of each run's iterations, pooled over the runs (thesis figure 5.7: reward distributions)."""
    pooled: dict[Any, list[float]] = defaultdict(list)
    for run in runs:
        found = curve(run.metrics, (name,))
        logged = found[2] if found is not None else []
        pooled[run.config.get(key)].extend(logged[int(len(logged) * (1 - share)) :])
    return {value: np.asarray(pooled[value]) for value in sorted(pooled) if pooled[value]}


def plot_distributions(groups: dict[Any, np.ndarray], key: str, name: str, path: Path) -> Path:
    """Normalized histograms (step outlines, shared bins) of ``groups``, one per key value."""
    plt = _pyplot()
    figure, axis = plt.subplots(figsize=(6, 4), layout="constrained")
    edges = np.histogram_bin_edges(np.concatenate(list(groups.values())), bins=30)
    for value, samples in groups.items():
        label = f"{key}={value} ({len(samples)} values)"
        axis.hist(samples, bins=edges, density=True, histtype="step", linewidth=1.5, label=label)
    axis.set_xlabel(name)
    axis.set_ylabel("density")
    axis.grid(alpha=0.3)
    axis.legend(fontsize=7)
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path


def _task_name(label: str) -> str:
    return label.split(" (", 1)[1].rstrip(")") if " (" in label else "default"


def _numbers(fields: dict[str, Any], prefix: str = "") -> dict[str, float]:
    """The per-evaluation means of ``fields`` (no ``_std``, no per-step lists)."""
    return {
        prefix + name: float(value)
        for name, value in fields.items()
        if not name.endswith("_std") and isinstance(value, int | float)
    }


def _eval_rows(run: RunRecord) -> list[dict[str, float]]:
    """The training-time evaluations of a run: ``{"step_count": frames, field: value}``."""
    return [
        {
            "step_count": int(row["frames"]),
            **_numbers(
                {k.removeprefix("eval/"): v for k, v in row.items() if k.startswith("eval/")}
            ),
        }
        for row in run.metrics
        if any(name.startswith("eval/") for name in row)
    ]


def marl_eval_data(settings: dict[str, list[RunRecord]], *, final: bool = False) -> dict[str, Any]:
    """The runs' evaluations in marl-eval's layout (see the module docstring), shaped as its
    ``create_matrices_for_rliable`` assumes: within an env every run has the same steps, and
    every step and ``absolute_metrics`` the same metrics.

    By default (``marl_eval.json``) the steps are the first K training-time evaluations, K the
    fewest any learner made; bots, which do not train, report their final evaluation at each
    of those steps (with no learner: one step at the run's end); ``absolute_metrics`` is the
    final evaluation. With ``final`` (``marl_eval_final.json``, the headline numbers) each run
    has one step, its final evaluation, in the task of its setting and in one task per tagged
    evaluation all of the env's runs have (``<task>:<tag>``: the zero-shot shapes,
    ``vs_<opponent>``)."""
    placed: dict[str, list[tuple[str, str, RunRecord]]] = defaultdict(list)
    for label, runs in settings.items():
        for run in runs:
            placed[run.summary["env"]].append((_task_name(label), run.summary["algo"], run))
    data: dict[str, Any] = {}
    for env, entries in placed.items():
        tables = _final_steps(entries) if final else _training_steps(entries)
        names = set.intersection(*(set(step) for *_, steps, _ in tables for step in steps))
        for task, algo, run, steps, last in tables:
            entry = {
                f"step_{index}": {
                    name: (int(value) if name == "step_count" else [value])
                    for name, value in sorted(step.items())
                    if name in names
                }
                for index, step in enumerate(steps)
            }
            entry["absolute_metrics"] = {
                name: [value] for name, value in sorted(last.items()) if name in names
            }
            tasks = data.setdefault(env, {}).setdefault(task, {})
            tasks.setdefault(algo, {})[f"run_{run.summary['seed']}"] = entry
    return data


def _training_steps(entries: list[tuple[str, str, RunRecord]]) -> list[tuple]:
    """``(task, algo, run, steps, final)``: the runs' training-time evaluations on one step
    grid, and their final evaluations."""
    evaluations = [_eval_rows(run) for _, _, run in entries]
    trained = [rows for rows in evaluations if rows]
    grid = [row["step_count"] for row in min(trained, key=len)] if trained else [None]
    tables = []
    for (task, algo, run), rows in zip(entries, evaluations, strict=True):
        last = _numbers(run.summary["eval"])
        steps = [
            {**(rows[index] if rows else last), "step_count": count or run.summary["frames"]}
            for index, count in enumerate(grid)
        ]
        tables.append((task, algo, run, steps, last))
    return tables


def _final_steps(entries: list[tuple[str, str, RunRecord]]) -> list[tuple]:
    """``(task, algo, run, [final], final)``: each run's final evaluation and its common
    tags' (one step, which is also the absolute metrics)."""
    tags = sorted(set.intersection(*(set(run.tagged) for _, _, run in entries)))
    tables = []
    for task, algo, run in entries:
        frames = {"step_count": run.summary["frames"]}
        for name, fields in [
            (task, run.summary["eval"]),
            *((f"{task}:{t}", run.tagged[t]) for t in tags),
        ]:
            final = _numbers(fields)
            tables.append((name, algo, run, [{**final, **frames}], final))
    return tables


def report(root: str | Path) -> Report:
    """Build the report of every run under ``root``; writes the files of the module docstring
    (``Report.files``: ``table``, ``plot``, ``marl_eval``, and ``steps`` / ``heatmaps`` when
    the runs recorded per-step curves / visit maps)."""
    root = Path(root)
    runs = find_runs(root)
    settings = group_settings(runs)
    rows = summarize_settings(settings)
    warnings = unequal_settings(runs)
    table = "".join(f"> **Not comparable.** {warning}\n\n" for warning in warnings)
    table += markdown_table(rows)
    files = {
        "table": root / "report.md",
        "plot": root / "report.png",
        "marl_eval": root / "marl_eval.json",
        "marl_eval_final": root / "marl_eval_final.json",
    }
    files["table"].write_text(table + "\n")
    plot_settings(settings, files["plot"])
    files["marl_eval"].write_text(json.dumps(marl_eval_data(settings), indent=1) + "\n")
    final = marl_eval_data(settings, final=True)
    files["marl_eval_final"].write_text(json.dumps(final, indent=1) + "\n")
    panels = step_curves(settings)
    if panels:
        files["steps"] = plot_steps(panels, root / "report_steps.png")
    heatmaps = visit_maps(settings)
    if heatmaps:
        title = "Where each team goes: visit density (mean over seeds)"
        files["heatmaps"] = plot_heatmaps(heatmaps, root / "report_heatmaps.png", title=title)
    return Report(rows=rows, table=table, files=files, warnings=warnings)


# ``phalanx report <dir> --markdown``: a results page laid out by ``<dir>/sections.yaml``

#: the manifest of :func:`results_page`, in the report directory.
MANIFEST = "sections.yaml"
#: what a manifest section may hold (``title`` and ``folders`` are required).
SECTION_KEYS = ("title", "folders", "text", "fields", "tags", "tag_fields", "against", "algos")
SECTION_KEYS += ("settings", "yardsticks", "bench", "tracks")
#: column headers of the evaluation fields.
FIELD_LABELS = {
    "coverage": "coverage",
    "success_rate": "success rate",
    "win_rate": "win rate",
    "alive_ratio": "alive ratio",
    "return": "return per agent",
    "steps": "steps",
}


def field_label(name: str) -> str:
    """A column header: :data:`FIELD_LABELS`, and ``<field>_vs_<bot>`` as ``<label> vs <bot>``
    (the per-bot scores of an evaluation against a mix of bots)."""
    base, sep, bot = name.partition("_vs_")
    if sep and base in FIELD_LABELS:
        return f"{FIELD_LABELS[base]} vs {bot}"
    return FIELD_LABELS.get(name, name)


#: the hand-written bots, listed after the learners.
BOTS = ("greedy", "scripted", "random")


@dataclass
class Row:
    """One row of a results table: a setting of one algorithm and its cells."""

    algo: str
    env: str = ""
    keys: dict[str, Any] = field(default_factory=dict)
    n: int = 0
    cells: dict[str, tuple[float, float]] = field(default_factory=dict)
    """Column -> ``(mean, sample std)``; a column a row lacks is printed ``-``."""
    train_time: tuple[float, float] | None = None
    runs: list[RunRecord] = field(default_factory=list, repr=False)


def _value_order(value: Any) -> tuple:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return (0, value, "")
    try:
        return (0, float(value), "")
    except (TypeError, ValueError):
        return (1, 0, str(value))


def _algo_order(algos: list[str] | None):
    """Sort key of an algorithm: the manifest's order, else learners by name, then the bots."""

    def order(algo: str) -> tuple:
        name = algo.split(" ")[0]
        if algos and name in algos:
            return (0, algos.index(name), algo)
        if name in BOTS:
            return (2, BOTS.index(name), algo)
        return (1, 0, algo)

    return order


def read_yaml(path: str | Path, what: str) -> Any:
    """The YAML file ``path``, parsed; an unreadable or invalid file is a ``ValueError`` of one
    sentence that names ``what`` the file is, its path and the line where the parser failed."""
    path = Path(path)
    try:
        return yaml.safe_load(path.read_text())
    except OSError as error:
        raise ValueError(f"{what} {str(path)!r} cannot be read ({error.strerror}).") from None
    except yaml.YAMLError as error:
        # where the broken construct began, else where the parser gave up
        mark = getattr(error, "context_mark", None) or getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise ValueError(f"{what} {str(path)!r} is not valid YAML{where}.") from None


def load_manifest(root: str | Path) -> dict[str, Any]:
    """``<root>/sections.yaml``, checked: a ``sections`` list of mappings, each with a
    ``title`` and its ``folders`` (a folder or glob pattern relative to ``root``, or a list)."""
    path = Path(root) / MANIFEST
    if not path.is_file():
        raise ValueError(f"no manifest {str(path)!r}: it lists the sections of the page.")
    manifest = read_yaml(path, "manifest") or {}
    sections = manifest.get("sections") if isinstance(manifest, dict) else None
    if not isinstance(sections, list) or not sections:
        raise ValueError(f"manifest {str(path)!r} needs a non-empty list 'sections'.")
    for index, section in enumerate(sections):
        if not isinstance(section, dict) or "title" not in section or "folders" not in section:
            raise ValueError(f"section {index} of {str(path)!r} needs a title and its folders.")
        unknown = sorted(set(section) - set(SECTION_KEYS))
        if unknown:
            raise ValueError(
                f"section {section['title']!r} of {str(path)!r} has unknown keys {unknown}; "
                f"a section may hold {list(SECTION_KEYS)}."
            )
        if isinstance(section["folders"], str):
            section["folders"] = [section["folders"]]
    return manifest


def section_runs(root: Path, section: dict[str, Any]) -> tuple[list[RunRecord], list[str]]:
    """The runs of a manifest section (each once) and one ``folder (N runs)`` note per
    folder pattern; a pattern that matches nothing under ``root`` is a ``ValueError``."""
    runs: dict[Path, RunRecord] = {}
    notes = []
    for pattern in section["folders"]:
        matches = sorted(path for path in root.glob(str(pattern)) if path.is_dir())
        if not matches:
            raise ValueError(
                f"section {section['title']!r} of {str(root / MANIFEST)!r} reads folder "
                f"{str(pattern)!r}, which is not under {str(root)!r}."
            )
        found = [run for match in matches for run in find_runs(match)]
        runs.update((run.path, run) for run in found)
        plural = "run" if len(found) == 1 else "runs"
        notes.append(f"`{(root / str(pattern)).as_posix()}` ({len(found)} {plural})")
    return list(runs.values()), notes


def _main_field(fields: dict[str, Any]) -> str:
    return next((name for name in MAIN_FIELDS if name in fields), "return")


def _section_fields(runs: list[RunRecord], section: dict[str, Any]) -> list[str]:
    """The final-evaluation columns: the section's ``fields``, else every field of
    :data:`FIELDS` that a run has."""
    if "fields" in section:
        return [str(name) for name in section["fields"] or []]
    return [name for name in FIELDS if any(name in run.summary["eval"] for run in runs)]


def _tag_columns(runs: list[RunRecord], section: dict[str, Any]) -> list[tuple[str, str]]:
    """``(tag, field)`` per tag column: the section's ``tags`` (default: every tag), each with
    its ``tag_fields`` (default: the tag's main field)."""
    tags = section["tags"] if "tags" in section else sorted({t for r in runs for t in r.tagged})
    columns = []
    for tag in tags:
        fields = next((run.tagged[tag] for run in runs if tag in run.tagged), None)
        if fields is None:
            continue
        for name in section.get("tag_fields") or [_main_field(fields)]:
            columns.append((str(tag), str(name)))
    return columns


def _tag_header(tag: str, name: str, columns: list[tuple[str, str]]) -> str:
    return tag if len({field for _, field in columns}) == 1 else f"{tag}: {name}"


def section_rows(runs: list[RunRecord], section: dict[str, Any]) -> tuple[list[Row], list[str]]:
    """One row per setting (env, algo and the values of the keys that vary between that
    pair's runs; see :func:`varying_keys`), sorted, and the varying keys (``against`` first)."""
    fields = _section_fields(runs, section)
    tag_columns = _tag_columns(runs, section)
    against_key = section.get("against")
    by_pair: dict[tuple[str, str], list[RunRecord]] = defaultdict(list)
    for run in runs:
        by_pair[(run.summary["env"], run.summary["algo"])].append(run)
    keys: list[str] = [against_key] if against_key else []
    groups: dict[tuple, list[RunRecord]] = {}
    for (env, algo), pair_runs in by_pair.items():
        varying = varying_keys(pair_runs)
        keys += [key for key in varying if key not in keys]
        for run in pair_runs:
            # repr: a value may be a list of mappings (an opponent_schedule), which no tuple
            # of it could hash
            values = tuple((key, repr(run.config.get(key))) for key in varying)
            groups.setdefault((env, algo, values), []).append(run)
    rows = []
    for (env, algo, _), group in groups.items():
        row = Row(algo=algo, env=env, n=len(group), runs=group)
        row.keys = {key: group[0].config.get(key, "-") for key in keys}
        for name in fields:
            values = [run.summary["eval"][name] for run in group if name in run.summary["eval"]]
            if values:
                row.cells[name] = mean_std(values)
        for tag, name in tag_columns:
            values = [
                run.tagged[tag][name]
                for run in group
                if tag in run.tagged and name in run.tagged[tag]
            ]
            if values:
                row.cells[f"{tag}: {name}"] = mean_std(values)
        if all(map(_trained, group)):
            times = [run.summary["wall_time_s"] for run in group if "wall_time_s" in run.summary]
            row.train_time = mean_std(times) if times else None
        rows.append(row)
    order = _algo_order(section.get("algos"))
    rows.sort(
        key=lambda row: (
            order(row.algo),
            row.env,
            tuple(_value_order(row.keys[key]) for key in keys),
        )
    )
    return rows, keys


def yardstick_rows(
    root: Path, section: dict[str, Any], runs: list[RunRecord]
) -> tuple[list[Row], str]:
    """Rows of the bots in the section's ``yardsticks`` files (``bench/zero_shot.py`` output:
    per bot label and shape the coverage of each run's episodes), pooled over the files, each
    shape under the tag column ``zs_<shape>`` (or ``<shape>``); and the command that made them."""
    pattern = str(section["yardsticks"])
    paths = sorted(root.glob(pattern))
    if not paths:
        raise ValueError(
            f"section {section['title']!r} of {str(root / MANIFEST)!r} reads yardsticks "
            f"{pattern!r}, which match no file under {str(root)!r}."
        )
    columns = {tag: name for tag, name in _tag_columns(runs, section)}
    pooled: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    commands = []
    for path in paths:
        data = json.loads(path.read_text())
        for label, shapes in data["coverage"].items():
            if label.split(" ")[0] not in BOTS:
                continue
            for shape, stats in shapes.items():
                tag = next((t for t in (f"zs_{shape}", shape) if t in columns), None)
                if tag is not None and columns[tag] == "coverage":
                    pooled[label][tag].extend(stats["runs"])
        command = (
            f"python bench/zero_shot.py <runs> --episodes {data['episodes']} "
            f"--size {data['size']} --max-steps {data['max_steps']} "
            f"--thin {' '.join(data['thin'])} --thick {' '.join(data['thick'])}"
        )
        if command not in commands:
            commands.append(command)
    rows = []
    for label, by_tag in pooled.items():
        algo, _, options = label.partition(" ")
        row = Row(algo=f"{algo} ({options})" if options else algo)
        row.cells = {f"{tag}: coverage": mean_std(values) for tag, values in by_tag.items()}
        row.n = max(len(values) for values in by_tag.values())
        rows.append(row)
    rows.sort(key=lambda row: _algo_order(section.get("algos"))(row.algo))
    landmarks = data.get("landmarks", {})
    note = (
        f"Bot rows: each bot played on the evaluation episodes of the runs given to "
        f"`{'`, `'.join(commands)}` (its output `{pattern}`)."
    )
    if landmarks:
        counts = ", ".join(f"{shape} {count}" for shape, count in landmarks.items())
        note += f" Agents per shape, one per landmark: {counts}."
    return rows, note


def _learner_label(label: str) -> bool:
    """Whether a ``bench/zero_shot.py`` label names a learner evaluated as trained: not a
    bot, and no ``--set`` change (a dotted ``key=value``) appended."""
    algo, *options = label.split(" ")
    return algo not in BOTS and not any("." in option.split("=")[0] for option in options)


def bench_cells(root: Path, section: dict[str, Any], runs: list[RunRecord], rows: list[Row]) -> str:
    """Take the zero-shot tag cells of learner rows from the section's ``bench`` files
    (``bench/zero_shot.py`` output, which records every run's coverage per shape) instead of
    the runs' ``eval_<tag>.json``: each file covers the runs of the folder it lies in, which
    must be the runs of one row, with as many values per shape as the row has runs. Returns
    the note naming the folders whose rows were read so."""
    pattern = str(section["bench"])
    paths = sorted(root.glob(pattern))
    if not paths:
        raise ValueError(
            f"section {section['title']!r} of {str(root / MANIFEST)!r} reads bench files "
            f"{pattern!r}, which match no file under {str(root)!r}."
        )
    columns = {tag for tag, name in _tag_columns(runs, section) if name == "coverage"}
    by_folder: dict[Path, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for path in paths:
        coverage = json.loads(path.read_text())["coverage"]
        for label, shapes in coverage.items():
            if _learner_label(label):
                for shape, stats in shapes.items():
                    by_folder[path.parent][shape].extend(stats["runs"])
    read = []
    for folder, shapes in by_folder.items():
        owners = [row for row in rows if any(folder in run.path.parents for run in row.runs)]
        if len(owners) != 1 or any(folder not in run.path.parents for run in owners[0].runs):
            raise ValueError(
                f"section {section['title']!r}: the bench files of {str(folder)!r} must cover "
                "the runs of exactly one row."
            )
        row = owners[0]
        for shape, values in shapes.items():
            tag = next((t for t in (f"zs_{shape}", shape) if t in columns), None)
            if tag is None:
                continue
            if len(values) != row.n:
                raise ValueError(
                    f"section {section['title']!r}: the bench files of {str(folder)!r} hold "
                    f"{len(values)} values for {shape!r}, the row has {row.n} runs."
                )
            row.cells[f"{tag}: coverage"] = mean_std(values)
        read.append(folder)
    names = ", ".join(f"`{folder.relative_to(root).as_posix()}`" for folder in sorted(read))
    return (
        f"The zero-shot columns of the rows from {names} are read from the `bench/zero_shot.py` "
        f"output in those folders (`{pattern}`), which records each run's coverage per shape."
    )


#: overrides left out of the derived commands: they change only what a run saves or prints.
SAVE_ONLY_KEYS = ("train.final_replay", "train.checkpoint_every", "train.progress", "eval.gif")
SAVE_ONLY_KEYS += ("logger.",)


def _read_overrides(run: RunRecord) -> dict[str, str] | None:
    """The run's Hydra overrides (``.hydra/overrides.yaml``) as key -> value, save-only keys
    (:data:`SAVE_ONLY_KEYS`) left out; ``None`` when the run recorded none."""
    path = run.path / ".hydra" / "overrides.yaml"
    if not path.is_file():
        return None
    items = {}
    for item in yaml.safe_load(path.read_text()) or []:
        key, _, value = str(item).partition("=")
        if not any(key == name or key.startswith(name) for name in SAVE_ONLY_KEYS):
            items.update(assist_override(key, value))
    return items


def _override_value(value: Any) -> str | None:
    """A config value as an override value (``None`` for lists and mappings)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, (tuple, list, dict)):
        return None
    return f"{value:g}" if isinstance(value, float) else str(value)


def _sweep_commands(items: list[dict[str, str]], keys: list[str], order) -> list[str]:
    """Fewest ``phalanx train [-m]`` command lines whose sweeps make exactly ``items`` (each
    the override values of a run with the override keys ``keys``)."""
    values = {
        key: sorted({item[key] for item in items}, key=lambda v, k=key: order(k, v)) for key in keys
    }
    varying = [key for key in keys if len(values[key]) > 1]
    distinct = {tuple(item[key] for key in keys) for item in items}
    product = int(np.prod([len(values[key]) for key in varying])) if varying else 1
    sweepable = all(
        not any(char in value for char in ",[]{}()") for key in varying for value in values[key]
    )
    if len(distinct) == product and sweepable:
        parts = [shlex.quote(f"{key}={','.join(values[key])}") for key in keys]
        return [" ".join(["phalanx train", *(["-m"] if varying else []), *parts])]
    best: list[str] | None = None
    for key in varying:
        split = [
            _sweep_commands([item for item in items if item[key] == value], keys, order)
            for value in values[key]
        ]
        commands = [command for part in split for command in part]
        if best is None or len(commands) < len(best):
            best = commands
    return best or []


def section_commands(runs: list[RunRecord], algos: list[str] | None = None) -> list[str]:
    """The training commands of ``runs``, from the Hydra overrides each run recorded
    (``.hydra/overrides.yaml``; save-only keys left out). A key that some runs override and
    another run with the same config-group choices (``algo=``, ``env=``, ...) does not is given
    that run's value from its ``config.yaml`` (where it has the key), so that runs made with
    the defaults join the sweeps of the others; runs with the same
    keys are then one ``-m`` sweep where their values form a full grid, else as few sweeps as
    make them. For runs without recorded overrides, one comment line naming the config keys
    that differ between them."""
    algo_order = _algo_order(algos)

    def order(key: str, value: str) -> tuple:
        return algo_order(value) if key == "algo" else _value_order(value)

    recorded: list[tuple[RunRecord, dict[str, str]]] = []
    unrecorded = []
    for run in runs:
        overrides = _read_overrides(run)
        if overrides is None:
            unrecorded.append(run)
        else:
            recorded.append((run, overrides))
    # config-group choices (``algo=``, ``env=``, ``experiment=``: keys no config holds) first
    groups = {key for run, items in recorded for key in items if key not in run.config}
    first_seen = list(dict.fromkeys(key for _, items in recorded for key in items))
    key_order = sorted(
        first_seen,
        key=lambda k: (k not in groups, k in ("seed", "threads"), first_seen.index(k)),
    )
    by_choice: dict[tuple, list[tuple[RunRecord, dict[str, str]]]] = defaultdict(list)
    for run, items in recorded:
        by_choice[tuple(sorted((k, v) for k, v in items.items() if k in groups))].append(
            (run, items)
        )
    for members in by_choice.values():
        keys = [key for key in key_order if any(key in items for _, items in members)]
        for run, items in members:
            for key in keys:
                if key not in items and key in run.config:
                    value = _override_value(run.config[key])
                    if value is not None:
                        items[key] = value
    by_keys: dict[frozenset[str], list[dict[str, str]]] = {}
    for _, items in recorded:
        by_keys.setdefault(frozenset(items), []).append(items)
    commands = []
    for keys, items in by_keys.items():
        commands += _sweep_commands(items, [key for key in key_order if key in keys], order)
    if unrecorded:
        varying = ["seed", *varying_keys(unrecorded)]
        spread = "; ".join(
            f"{key}={_distinct((run.config.get(key) for run in unrecorded), ',')}"
            for key in varying
        )
        commands.append(
            f"# {len(unrecorded)} runs without recorded overrides; they differ in: {spread}"
        )
    return commands


def preset_drift(runs: list[RunRecord]) -> tuple[dict[str, tuple[set, set]], list[str]]:
    """What the runs' recorded commands would give today but the runs did not run with:
    ``{key: (values the runs ran with, values today)}`` over the keys whose value differs
    (bookkeeping keys excepted), from composing each distinct recorded command again, and the
    errors of the commands that no longer compose."""
    drift: dict[str, tuple[set, set]] = {}
    errors = set()
    for run in runs:
        overrides = _read_overrides(run)
        if overrides is None:
            continue
        today = _composed_today(
            tuple(sorted((k, v) for k, v in overrides.items() if not _ignored(k)))
        )
        if isinstance(today, str):
            errors.add(today)
            continue
        for key, value in today.items():
            if _ignored(key) or key not in run.config or run.config[key] == value:
                continue
            then, now = drift.setdefault(key, (set(), set()))
            then.add(_format_value(run.config[key]))
            now.add(_format_value(value))
    return drift, sorted(errors)


@functools.cache
def _composed_today(command: tuple[tuple[str, str], ...]) -> dict[str, Any] | str:
    """The flattened config that ``command`` (override pairs) composes today, or the first
    line of the error it raises; once per command (a page's sections share runs)."""
    from phalanx.config import compose

    try:
        cfg = compose([f"{key}={value}" for key, value in command])
    except Exception as error:  # a key or value the code no longer takes
        return str(error).splitlines()[0]
    return _flatten(OmegaConf.to_container(cfg, resolve=True))


def drift_note(runs: list[RunRecord]) -> str:
    """The line under a section's commands when they would not remake its runs today."""
    drift, errors = preset_drift(runs)
    parts = []
    if drift:
        changes = ", ".join(
            f"`{key}` ({'/'.join(sorted(then))}; today {'/'.join(sorted(now))})"
            for key, (then, now) in sorted(drift.items())
        )
        parts.append(
            f"> **The presets have changed since these runs.** The commands above give today "
            f"other values than the runs ran with: {changes}; add the runs' values to the "
            "commands to remake them."
        )
    if errors:
        parts.append("> **Some of these commands no longer compose:** " + "; ".join(errors))
    return "\n\n".join(parts)


def _distinct(values, sep: str = "/") -> str:
    found = sorted({value for value in values if value is not None}, key=_value_order)
    return sep.join(str(value) for value in found)


def _env_changes(runs: list[RunRecord], prefix: str) -> list[str]:
    """``env.<key>=<values>`` for every config key under ``prefix`` (``eval.env.``,
    ``eval.zero_shot_env.``) over ``runs``, in key order (``a/b`` where they differ)."""
    keys = sorted({key for run in runs for key in run.config if key.startswith(prefix)})
    return [
        f"env.{key.removeprefix(prefix)}="
        + (_distinct(_override_value(run.config.get(key)) for run in runs) or "null")
        for key in keys
    ]


def _evaluation_env(runs: list[RunRecord]) -> str:
    """Which env the final evaluation played: the training env, or the one that the last
    ``env_schedule`` phase and the ``eval.env`` changes make of it."""
    changes = _env_changes(runs, "eval.env.")
    scheduled = any(run.config.get("env_schedule") for run in runs)
    if not changes and not scheduled:
        return "the training env"
    described = ", ".join(f"`{change}`" for change in changes)
    return (
        "the evaluation env (the training env"
        + (" of the last `env_schedule` phase" if scheduled else "")
        + (f" with {described}" if described else "")
        + ")"
    )


def _column_notes(
    runs: list[RunRecord], fields: list[str], tag_columns: list[tuple[str, str]]
) -> str:
    """Where each column's numbers come from, with the episode counts the runs recorded."""
    notes = []
    if fields:
        episodes = _distinct(run.config.get("eval.final_episodes") for run in runs)
        opponent = _distinct(run.config.get("eval.opponent") for run in runs)
        notes.append(
            f"{', '.join(field_label(name) for name in fields)}: the final "
            f"evaluation at the end of training, on {_evaluation_env(runs)}"
            + (f" against `eval.opponent={opponent}`" if opponent else "")
            + (f", {episodes} episodes per run" if episodes else "")
        )
    by_tag: dict[str, list[str]] = defaultdict(list)
    for tag, name in tag_columns:
        by_tag[tag].append(name)
    groups: dict[str, list[str]] = defaultdict(list)
    for tag, names in by_tag.items():
        tagged = [run for run in runs if tag in run.tagged]
        episodes = _distinct(
            int(run.tagged[tag]["episodes"]) for run in tagged if "episodes" in run.tagged[tag]
        )
        what = " and ".join(field_label(name) for name in names)
        if tagged and all(
            tag in {str(shape) for shape in run.config.get("eval.zero_shot", ())} for run in tagged
        ):
            changes = " ".join(_env_changes(tagged, "eval.zero_shot_env."))
            source = (
                f"{what} zero-shot on the shape named by the column, evaluated at the end of "
                f"training (`eval.zero_shot`) with `{changes}`"
            )
        else:
            source = (
                f"{what} of the run's `eval_<column>.json` (`phalanx evaluate ... tag=<column>`)"
            )
        groups[source + (f", {episodes} episodes per run" if episodes else "")].append(tag)
    for description, tags in groups.items():
        notes.append(f"{', '.join(tags)}: {description}")
    return "Columns: " + "; ".join(notes) + "." if notes else ""


def _settings_line(runs: list[RunRecord], keys: list[str]) -> str:
    """``key=value`` of each config key in ``keys`` over ``runs`` (``a/b`` where they differ;
    keys no run has are left out)."""
    found = []
    for key in keys:
        values = _distinct(_format_value(run.config[key]) for run in runs if key in run.config)
        if values:
            found.append(f"`{key}={values}`")
    if not found:
        return ""
    differ = any("/" in item for item in found)
    return (
        "Settings: "
        + ", ".join(found)
        + (" (a/b: the values differ between runs)." if differ else ".")
    )


def _format(stats: tuple[float, float] | None, digits: int = 2) -> str:
    if stats is None:
        return "-"
    mean, std = stats
    return f"{mean:.{digits}f} ± {std:.{digits}f}"


def _format_value(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    return "null" if value is None else str(value)


def section_markdown(root: Path, section: dict[str, Any]) -> str:
    """One section of the page: title, text, table, column notes, folders and commands."""
    runs, folder_notes = section_runs(root, section)
    rows, keys = section_rows(runs, section)
    fields = _section_fields(runs, section)
    tag_columns = _tag_columns(runs, section)
    notes = [_settings_line(runs, section.get("settings") or [])]
    notes.append(_column_notes(runs, fields, tag_columns))
    if section.get("bench"):
        notes.append(bench_cells(root, section, runs, rows))
    if section.get("yardsticks"):
        bots, note = yardstick_rows(root, section, runs)
        rows += bots
        notes.append(note)
    tables = track_tables(rows, keys, section.get("tracks"), fields, tag_columns)
    commands = section_commands(runs, section.get("algos"))
    parts = [f"## {section['title']}"]
    if section.get("text"):
        parts.append(" ".join(str(section["text"]).split()))
    parts += tables
    parts += [f"> **Not comparable.** {warning}" for warning in unequal_settings(runs, keys)]
    parts += [note for note in notes if note]
    parts.append(f"Runs: {', '.join(folder_notes)}, trained with:")
    parts.append("```bash\n" + "\n".join(commands) + "\n```")
    drift = drift_note(runs)
    if drift:
        parts.append(drift)
    return "\n\n".join(parts)


def markdown_rows(
    rows: list[Row], keys: list[str], fields: list[str], tag_columns: list[tuple[str, str]]
) -> str:
    """The markdown table of ``rows``: algo (and env when several), ``keys``, n, the fields,
    the tagged columns and the train time."""
    envs = sorted({row.env for row in rows if row.env})
    header = ["algo", *(["env"] if len(envs) > 1 else []), *(f"`{key}`" for key in keys), "n"]
    header += [field_label(name) for name in fields]
    header += [_tag_header(tag, name, tag_columns) for tag, name in tag_columns]
    header.append("train time (s)")
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        cells = [row.algo, *([row.env or "-"] if len(envs) > 1 else [])]
        cells += [_format_value(row.keys.get(key, "-")) if row.keys else "-" for key in keys]
        cells.append(str(row.n))
        cells += [_format(row.cells.get(name)) for name in fields]
        cells += [_format(row.cells.get(f"{tag}: {name}")) for tag, name in tag_columns]
        cells.append(_format(row.train_time, 0))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def track_tables(
    rows: list[Row],
    keys: list[str],
    track_key: str | None,
    fields: list[str],
    tag_columns: list[tuple[str, str]],
) -> list[str]:
    """One table, or with a section's ``tracks: <key>`` (e.g. ``assist``) one table per value
    of that key, each titled with it: ``none`` (the pure-learning track, the headline) first,
    then the others in order. Rows without the key (bots from a bench file) join every track."""
    if not track_key or track_key not in keys:
        return [markdown_rows(rows, keys, fields, tag_columns)]
    values = {row.keys[track_key] for row in rows if row.keys and track_key in row.keys}
    order = sorted(values, key=lambda value: (value not in ("none", None), _value_order(value)))
    others = [key for key in keys if key != track_key]
    tables = []
    for value in order:
        track = [row for row in rows if not row.keys or row.keys.get(track_key, value) == value]
        title = f"**`{track_key}={_format_value(value)}`**" + (
            " (headline: no hand-written rule chooses moves)" if value == "none" else ""
        )
        tables.append(title + "\n\n" + markdown_rows(track, others, fields, tag_columns))
    return tables


def results_page(root: str | Path) -> str:
    """The markdown results page of the runs under ``root`` (``phalanx report <root>
    --markdown``): an opening paragraph, then one section per entry of ``<root>/sections.yaml``
    (:func:`load_manifest`), every number computed from the run files; writes nothing."""
    root = Path(root)
    run_dirs(root)
    manifest = load_manifest(root)
    shown = root.as_posix().rstrip("/") + "/"
    intro = " ".join(str(manifest.get("intro", "")).split())
    opening = (
        (intro + " " if intro else "")
        + f"This page is generated from the run files archived in `{shown}` (each run's "
        "`summary.json`, `config.yaml`, `eval_<tag>.json` and recorded Hydra overrides), laid "
        f"out by `{shown}{MANIFEST}`; regenerate it with `phalanx report {shown} --markdown > "
        "RESULTS.md` instead of editing it. Each row is one setting: n runs (seeds), each cell "
        "the mean ± sample standard deviation over them, train time the training wall-clock "
        "seconds (`wall_time_s`). Under each table are the commands that trained its runs, "
        "rebuilt from the overrides they recorded, and a note where today's presets would "
        "give those commands other values than the runs ran with; each run's `config.yaml` "
        "holds its full resolved configuration."
    )
    sections = [section_markdown(root, section) for section in manifest["sections"]]
    title = manifest.get("title", "Results")
    return "\n\n".join([f"# {title}", opening, *sections]) + "\n"
