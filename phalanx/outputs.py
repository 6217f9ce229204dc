"""Run outputs: ``metrics.csv`` (one row per iteration), torchrl loggers, ``curves.png``.

``metrics.csv`` is written here, not by torchrl's ``CSVLogger`` (which writes one file per
scalar): one row per iteration, one column per metric, the union of all metrics seen so far
(metrics not logged at an iteration, e.g. ``eval/...`` between evaluations, are empty).
Every row is also sent to the run's torchrl logger (:mod:`phalanx.tracking`).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import yaml

#: x-axis and the curves of ``curves.png`` (the first present name of each tuple is drawn;
#: a run that evaluates only at its end, ``eval.every=0``, shows its training coverage).
CURVES = (
    ("train/episode_return", "train/reward"),
    ("eval/coverage", "eval/win_rate", "eval/return", "train/coverage", "train/win_rate"),
    ("train/td_loss",),
)


class MetricsLog:
    """Rows of scalar metrics, kept in memory and rewritten to ``metrics.csv`` at every row."""

    def __init__(self, path: Path, *, logger=None, rows: list[dict[str, float]] | None = None):
        self.path = Path(path)
        self.logger = logger
        self.rows: list[dict[str, float]] = list(rows or [])

    @classmethod
    def resume(cls, path: Path, *, iterations: int, logger=None) -> MetricsLog:
        """The rows of an earlier invocation, up to the checkpointed ``iterations``."""
        rows = [row for row in read_metrics(path) if row.get("iteration", 0) <= iterations]
        return cls(path, logger=logger, rows=rows)

    def append(self, row: dict[str, float]) -> None:
        self.rows.append(dict(row))
        self._write()
        if self.logger is not None:
            step = int(row.get("frames", len(self.rows)))
            for name, value in row.items():
                self.logger.log_scalar(name, float(value), step=step)

    def _write(self) -> None:
        columns = list(dict.fromkeys(name for row in self.rows for name in row))
        tmp = self.path.with_suffix(".csv.tmp")
        with open(tmp, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=columns)
            writer.writeheader()
            writer.writerows(self.rows)
        tmp.replace(self.path)


#: columns that count (written as integers, also after a resume read them back).
COUNT_COLUMNS = ("iteration", "frames")


def _number(name: str, value: str) -> float:
    number = float(value)
    return int(number) if name in COUNT_COLUMNS else number


def read_metrics(path: Path) -> list[dict[str, float]]:
    """``metrics.csv`` as a list of rows (empty cells left out; ``iteration`` and ``frames``
    int, the rest float)."""
    path = Path(path)
    if not path.is_file():
        return []
    with open(path, newline="") as handle:
        return [
            {name: _number(name, value) for name, value in row.items() if value not in ("", None)}
            for row in csv.DictReader(handle)
        ]


def curve(rows: list[dict[str, float]], names: tuple[str, ...]) -> tuple[str, list, list] | None:
    """``(name, frames, values)`` of the first of ``names`` present in ``rows``."""
    for name in names:
        points = [(row["frames"], row[name]) for row in rows if name in row and "frames" in row]
        points = [(x, y) for x, y in points if not math.isnan(y)]
        if points:
            return name, [x for x, _ in points], [y for _, y in points]
    return None


def _labelled_curves(rows: list[dict[str, float]], label_of) -> dict[str, tuple[list, list]]:
    """``{label: (frames, values)}`` of every column that ``label_of`` names (else ``None``)."""
    found = {}
    for key in sorted({key for row in rows for key in row}):
        label = label_of(key)
        points = curve(rows, (key,)) if label is not None else None
        if points is not None:
            found[label] = points[1:]
    return found


def group_curves(rows: list[dict[str, float]], name: str) -> dict[str, tuple[list, list]]:
    """``{group: (frames, values)}`` of ``train/<group>/<metric>`` for ``name = train/<metric>``.

    Runs with several trained groups (battle self-play, several formation teams) log their
    learners' metrics per group; ``curves.png`` draws one line per group for them.
    """
    prefix, _, metric = name.partition("/")

    def group(key: str) -> str | None:
        parts = key.split("/")
        return parts[1] if len(parts) == 3 and (parts[0], parts[2]) == (prefix, metric) else None

    return _labelled_curves(rows, group)


def opponent_curves(rows: list[dict[str, float]], name: str) -> dict[str, tuple[list, list]]:
    """``{opponent: (frames, values)}`` of ``<name>_vs_<opponent>``: an evaluation against a mix
    of bots scores each bot too (``eval/win_rate_vs_scripted``, ...)."""
    prefix = f"{name}_vs_"
    return _labelled_curves(
        rows, lambda key: key.removeprefix(prefix) if key.startswith(prefix) else None
    )


def plot_curves(rows: list[dict[str, float]], path: Path, *, title: str = "") -> Path:
    """``curves.png``: training return, the main eval metric (and its per-bot scores against a
    mix of bots) and the TD loss against frames."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, len(CURVES), figsize=(4.2 * len(CURVES), 3.4))
    for axis, names in zip(axes, CURVES, strict=False):
        found = curve(rows, names)
        if found is not None:
            name, frames, values = found
            marker = "." if len(values) < 30 else None
            opponents = opponent_curves(rows, name)
            axis.plot(frames, values, marker=marker, label="pooled" if opponents else None)
            for opponent, (x, y) in opponents.items():
                axis.plot(x, y, marker=marker, linestyle="--", label=f"vs {opponent}")
            if opponents:
                axis.legend(fontsize="small")
        else:
            groups = group_curves(rows, names[0])
            if not groups:
                axis.set_title(f"{names[0]} (not logged)")
                continue
            name = names[0].replace("/", "/<group>/", 1)
            for group, (frames, values) in groups.items():
                axis.plot(frames, values, label=group)
            axis.legend(fontsize="small")
        axis.set_title(name)
        axis.set_xlabel("frames")
        axis.grid(alpha=0.3)
    figure.suptitle(title)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return Path(path)


def record_overrides(run_dir: Path, overrides: list[str]) -> None:
    """Write a run's overrides where ``phalanx train`` (Hydra) keeps them,
    ``.hydra/overrides.yaml``, so ``phalanx report`` prints the commands of runs that the
    bench scripts trained through :func:`phalanx.train.train`."""
    (Path(run_dir) / ".hydra").mkdir(exist_ok=True)
    (Path(run_dir) / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(list(overrides)))
