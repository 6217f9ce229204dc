"""Experiment tracking: the run's torchrl logger (``logger.backend``) and what a tracker shows
besides the per-iteration scalars of ``metrics.csv``.

- **Names.** A run is ``logger.run_name`` (default ``<env>-<algo>-s<seed>``, e.g.
  ``formation-mapf_dqn-s0``) in ``logger.group`` (default: a ``-m`` sweep's directory, so the
  runs of one sweep group together; none for a single run): W&B's run name and group, an MLflow
  run name and ``group`` tag in the experiment ``logger.project``, TensorBoard's directory
  ``<run dir>/logs/<run name>``.
- **Config.** The composed config, flattened to dotted keys (``algo.lr``), as hyper-parameters
  (TensorBoard's hparams, W&B's config, MLflow's params), once when the run starts.
- **Outputs.** At the end: the final evaluation as ``final/<field>`` scalars; ``episode.gif``
  as a video (TensorBoard: an animated image; W&B: ``wandb.Video``; MLflow: an artifact) and
  ``curves.png`` as an image (MLflow: an artifact, with ``summary.json``).
- **Resume.** The logger's state is saved in the checkpoint; ``resume`` (and an opponent
  switch) continues the same TensorBoard directory, W&B run (``resume="must"``) or MLflow run.
- **MLflow** runs against ``logger.uri``, default the ``MLFLOW_TRACKING_URI`` environment
  variable, else a local SQLite store ``sqlite:///<cwd>/mlflow.db`` (MLflow's own default,
  so ``mlflow ui`` started in the same directory shows the runs). torchrl's MLflow logger points
  at a ``file:`` store, which MLflow 3.10 and later refuse, and makes each run an experiment.

A missing package is an :class:`ImportError` naming what to install.
"""

from __future__ import annotations

import importlib.util
import io
import json
import os
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf
from torchrl.record.loggers import Logger, TensorboardLogger, WandbLogger, get_logger
from torchrl.record.loggers.mlflow import MLFlowLogger

#: torchrl logger name -> the Python package it needs (and the extra that installs it).
BACKEND_PACKAGES = {"tensorboard": "tensorboard", "wandb": "wandb", "mlflow": "mlflow"}


def run_name(cfg: DictConfig, env_name: str, algo_name: str) -> str:
    """``logger.run_name``, or ``<env>-<algo>-s<seed>``."""
    return cfg.logger.run_name or f"{env_name}-{algo_name}-s{cfg.seed}"


def tracking_uri(uri: str | None) -> str:
    """The MLflow tracking store: ``uri``, ``$MLFLOW_TRACKING_URI``, or ``mlflow.db`` here."""
    return uri or os.environ.get("MLFLOW_TRACKING_URI") or f"sqlite:///{Path.cwd() / 'mlflow.db'}"


def open_logger(
    cfg: DictConfig,
    *,
    run_dir: Path,
    env_name: str,
    algo_name: str,
    state: dict[str, Any] | None = None,
) -> Logger | None:
    """The run's torchrl logger (``None`` for ``logger.backend=none``); ``state`` (a
    checkpoint's ``logger``) continues the saved run instead of starting one and logging the
    config."""
    backend = cfg.logger.backend
    if backend == "none":
        return None
    package = BACKEND_PACKAGES.get(backend)
    if package is not None and importlib.util.find_spec(package) is None:
        raise ImportError(
            f"logger.backend={backend} needs the '{package}' package: "
            f"pip install {package} (or pip install 'phalanx[loggers]')."
        )
    name = run_name(cfg, env_name, algo_name)
    if backend == "mlflow":
        logger = MLflowRun(
            experiment=cfg.logger.project,
            uri=tracking_uri(cfg.logger.uri),
            run_name=name,
            group=cfg.logger.group,
            run_id=(state or {}).get("local", {}).get("run_id"),
        )
    else:
        # TensorBoard and CSV continue by writing into the same directory again; torchrl's
        # saved TensorBoard state names the directory with the run name already in it, which
        # get_logger would append once more
        wandb = {"project": cfg.logger.project, "group": cfg.logger.group}
        logger = get_logger(
            backend,
            logger_name=str(run_dir / "logs"),
            experiment_name=name,
            **({"wandb_kwargs": wandb, "state_dict": state} if backend == "wandb" else {}),
        )
    if state is None:
        logger.log_hparams(hyperparameters(cfg))
    return logger


def hyperparameters(cfg: DictConfig) -> dict[str, str | int | float | bool]:
    """``cfg`` flattened to ``{"algo.lr": 0.0001, ...}``; lists and nulls as text."""
    flat: dict[str, str | int | float | bool] = {}

    def walk(node: Any, prefix: str) -> None:
        if isinstance(node, dict):
            for key, value in node.items():
                walk(value, f"{prefix}{key}.")
        elif isinstance(node, bool | int | float | str):
            flat[prefix[:-1]] = node
        else:
            flat[prefix[:-1]] = json.dumps(node)

    walk(OmegaConf.to_container(cfg, resolve=True), "")
    return flat


def log_outputs(logger: Logger | None, run_dir: Path, summary: dict[str, Any]) -> None:
    """The final evaluation as ``final/<field>`` scalars, then the GIF and the curves (those
    written), at the run's last frame; closes the logger."""
    if logger is None:
        return
    step = int(summary["frames"])
    for field, value in summary["eval"].items():
        if isinstance(value, int | float):
            logger.log_scalar(f"final/{field}", float(value), step=step)
    files = {name: run_dir / name for name in ("episode.gif", "curves.png", "summary.json")}
    files = {name: path for name, path in files.items() if path.is_file()}
    if isinstance(logger, MLflowRun):
        logger.log_artifacts(list(files.values()))
    elif isinstance(logger, WandbLogger):
        _wandb_media(logger, files)
    elif isinstance(logger, TensorboardLogger):
        _tensorboard_media(logger, files, step)
    logger.shutdown()


def _wandb_media(logger: Logger, files: dict[str, Path]) -> None:
    import wandb

    media = {}
    if "episode.gif" in files:
        media["media/episode"] = wandb.Video(str(files["episode.gif"]), format="gif")
    if "curves.png" in files:
        media["media/curves"] = wandb.Image(str(files["curves.png"]))
    if media:
        logger.experiment.log(media)


def _tensorboard_media(logger: Logger, files: dict[str, Path], step: int) -> None:
    """The GIF as TensorBoard's animated image (what ``add_video`` writes, without moviepy)."""
    import numpy as np
    from PIL import Image
    from tensorboard.compat.proto.summary_pb2 import Summary

    writer = logger.experiment
    if "episode.gif" in files:
        data = files["episode.gif"].read_bytes()
        with Image.open(io.BytesIO(data)) as gif:
            width, height = gif.size
        image = Summary.Image(height=height, width=width, colorspace=3, encoded_image_string=data)
        summary = Summary(value=[Summary.Value(tag="media/episode", image=image)])
        writer._get_file_writer().add_summary(summary, step)
    if "curves.png" in files:
        with Image.open(files["curves.png"]) as png:
            pixels = np.asarray(png.convert("RGB"))
        writer.add_image("media/curves", pixels, global_step=step, dataformats="HWC")
    writer.flush()


class MLflowRun(MLFlowLogger):
    """torchrl's MLflow logger on one named run of the experiment ``experiment`` (tagged
    ``group``), on the store ``uri``; ``run_id`` continues a saved run."""

    def __init__(
        self,
        *,
        experiment: str,
        uri: str,
        run_name: str,
        group: str | None = None,
        run_id: str | None = None,
    ) -> None:
        self._run = {"run_name": run_name, "run_id": run_id}
        self._run_tags = {"group": group} if group else {}
        super().__init__(exp_name=experiment, tracking_uri=uri)

    def _create_experiment(self):
        import mlflow

        experiment = mlflow.get_experiment_by_name(self._mlflow_kwargs["name"])
        self.id = (
            mlflow.create_experiment(self._mlflow_kwargs["name"])
            if experiment is None
            else experiment.experiment_id
        )
        if self._run["run_id"] is not None:
            return mlflow.start_run(run_id=self._run["run_id"])
        return mlflow.start_run(
            experiment_id=self.id, run_name=self._run["run_name"], tags=self._run_tags
        )

    def _checkpoint_state(self) -> dict[str, Any]:
        return {"run_id": self.experiment.info.run_id}

    def log_artifacts(self, paths: list[Path]) -> None:
        import mlflow

        for path in paths:
            mlflow.log_artifact(str(path), run_id=self.experiment.info.run_id)

    def shutdown(self, timeout: float | None = None) -> None:
        import mlflow

        mlflow.end_run()
