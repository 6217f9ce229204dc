"""Experiment tracking (``phalanx.tracking``): run names, the config as hyper-parameters, the
final evaluation, GIF and curves, and one tracker run across a resume, for TensorBoard, MLflow
(a local SQLite store) and W&B (offline)."""

from __future__ import annotations

from pathlib import Path

import pytest

from phalanx.config import compose
from phalanx.tracking import hyperparameters, run_name
from phalanx.train import resume

#: the tiny formation run: 4 iterations of 20 frames, stopped after 2 and resumed to the end.
FRAMES = [20, 40, 60, 80]


def _stopped_and_resumed(tiny: dict, run_dir: Path, backend: str, *extra: str) -> dict:
    overrides = [f"logger.backend={backend}", "train.stop_after_iterations=2", *extra]
    stopped = tiny["train"](run_dir, tiny["formation"] + overrides)
    assert stopped == {"stopped_at_iteration": 2, "frames": 40}
    return resume(run_dir, ["train.stop_after_iterations=null"])


def test_the_config_is_flattened_to_dotted_hyperparameters(tiny) -> None:
    cfg = compose(tiny["formation"])
    flat = hyperparameters(cfg)
    assert flat["algo.lr"] == cfg.algo.lr and flat["env.height"] == 8 and flat["seed"] == 0
    assert flat["algo.hidden_sizes"] == "[16]" and flat["env.n_agents"] == "null"
    assert all(isinstance(value, bool | int | float | str) for value in flat.values())


def test_runs_are_named_env_algo_seed_unless_named(tiny) -> None:
    assert run_name(compose(tiny["formation"] + ["seed=3"]), "formation", "mapf_dqn") == (
        "formation-mapf_dqn-s3"
    )
    assert (
        run_name(compose(tiny["formation"] + ["logger.run_name=mine"]), "formation", "x") == "mine"
    )


def test_tensorboard_gets_hparams_scalars_final_fields_and_media_in_one_directory(
    tmp_path: Path, tiny
) -> None:
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    summary = _stopped_and_resumed(tiny, tmp_path / "run", "tensorboard")
    (log_dir,) = (tmp_path / "run" / "logs").iterdir()
    assert log_dir.name == "formation-mapf_dqn-s0"
    frames, images, final, hparams = [], {}, {}, []
    for events in sorted(log_dir.rglob("events.out.tfevents.*")):
        accumulator = EventAccumulator(str(events), size_guidance={"images": 0, "scalars": 0})
        accumulator.Reload()
        tags = accumulator.Tags()
        hparams += list(accumulator._plugin_to_tag_to_content.get("hparams", {}))
        if "frames" in tags["scalars"]:
            frames += [event.step for event in accumulator.Scalars("frames")]
        for tag in tags["images"]:
            images[tag] = accumulator.Images(tag)[-1].encoded_image_string[:4]
        final.update(
            {tag: accumulator.Scalars(tag)[-1].value for tag in tags["scalars"] if "final/" in tag}
        )
    assert sorted(frames) == FRAMES  # the resumed half in the same directory
    assert images == {"media/episode": b"GIF8", "media/curves": b"\x89PNG"}
    assert final["final/coverage"] == pytest.approx(summary["eval"]["coverage"])
    assert hparams  # the config, once


def test_mlflow_keeps_one_named_run_with_params_metrics_and_artifacts_across_a_resume(
    tmp_path: Path, monkeypatch, tiny
) -> None:
    mlflow = pytest.importorskip("mlflow")
    monkeypatch.chdir(tmp_path)  # MLflow's artifact store lands beside the SQLite file
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    summary = _stopped_and_resumed(tiny, tmp_path / "run", "mlflow", f"logger.uri={uri}")
    client = mlflow.MlflowClient(tracking_uri=uri)
    (experiment,) = [e for e in client.search_experiments() if e.name == "phalanx"]
    (run,) = client.search_runs([experiment.experiment_id])
    assert run.info.run_name == "formation-mapf_dqn-s0" and run.info.status == "FINISHED"
    assert float(run.data.params["algo.lr"]) == compose(tiny["formation"]).algo.lr
    history = client.get_metric_history(run.info.run_id, "frames")
    assert sorted(metric.step for metric in history) == FRAMES
    assert run.data.metrics["final/coverage"] == pytest.approx(summary["eval"]["coverage"])
    artifacts = {artifact.path for artifact in client.list_artifacts(run.info.run_id)}
    assert artifacts == {"episode.gif", "curves.png", "summary.json"}


def test_wandb_names_groups_and_resumes_the_same_run(tmp_path: Path, monkeypatch, tiny) -> None:
    wandb = pytest.importorskip("wandb")
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    inits = []
    real_init = wandb.init

    def spy(**kwargs):
        run = real_init(**kwargs)
        inits.append({**kwargs, "run_id": run.id})
        return run

    monkeypatch.setattr(wandb, "init", spy)
    _stopped_and_resumed(tiny, tmp_path / "run", "wandb", "logger.group=sweep-a")
    first, resumed = inits
    assert first["name"] == "formation-mapf_dqn-s0" and first["group"] == "sweep-a"
    assert first["project"] == "phalanx"
    assert resumed["resume"] == "must" and resumed["run_id"] == first["run_id"]
    media = tmp_path / "run" / "logs" / "wandb" / "latest-run" / "files" / "media"
    assert [path.relative_to(media).parts[:2] for path in media.rglob("*.gif")] == [
        ("videos", "media")
    ]
    assert [path.relative_to(media).parts[:2] for path in media.rglob("*.png")] == [
        ("images", "media")
    ]
