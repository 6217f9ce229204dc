"""Sweeps past one process: the ``local`` launcher preset (joblib) runs a 2-job multirun, each
job in its own worker writing its run outputs; the cluster presets compose their values."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hydra import compose as hydra_compose
from hydra import initialize_config_module
from hydra.core.global_hydra import GlobalHydra
from hydra.errors import MissingConfigException

from phalanx.cli import main
from phalanx.config import CONFIG_MODULE, register_configs
from phalanx.outputs import read_metrics

#: two tiny jobs, one per baseline: 7x7 formation, 3 agents, two iterations of 16 frames.
SWEEP = [
    "env=formation",
    "algo=centralized,maddpg",
    "env.height=7",
    "env.width=7",
    "env.n_landmarks=3",
    "env.view_radius=1",
    "env.max_steps=8",
    "collector.num_envs=2",
    "train.total_frames=32",
    "train.progress=false",
    "eval.every=0",
    "eval.episodes=2",
    "eval.final_episodes=2",
    "eval.gif=false",
    "device=cpu",
    "algo.learning_starts=4",
    "algo.updates_per_batch=1",
    "algo.buffer.capacity=200",
    "algo.buffer.batch_size=8",
    "algo.hidden_sizes=[8]",
    "algo.channels=[4]",
]


def launcher_config(name: str):
    register_configs()
    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        cfg = hydra_compose(
            config_name="config", overrides=[f"hydra/launcher={name}"], return_hydra_config=True
        )
    GlobalHydra.instance().clear()
    return cfg.hydra.launcher


def sweep_jobs(sweep_dir: Path, launcher: str) -> list[tuple[Path, dict]]:
    """``(job dir, summary)`` of the SWEEP's two jobs, checked alike: one per baseline, each a
    full run of 32 frames with its checkpoint, launched by ``launcher`` (Hydra's record)."""
    jobs = []
    for job, algo in (("0", "centralized"), ("1", "maddpg")):
        job_dir = sweep_dir / job
        summary = json.loads((job_dir / "summary.json").read_text())
        assert summary["algo"] == algo and summary["frames"] == 32
        assert (job_dir / "checkpoint.pt").is_file()
        assert launcher in (job_dir / ".hydra" / "hydra.yaml").read_text()
        jobs.append((job_dir, summary))
    return jobs


def test_local_launcher_runs_a_two_job_sweep_in_parallel_workers(tmp_path: Path, capfd) -> None:
    from joblib.externals.loky import get_reusable_executor

    sweep_dir = tmp_path / "sweep"
    argv = ["train", "-m", "hydra/launcher=local", *SWEEP, f"hydra.sweep.dir={sweep_dir}"]
    try:
        assert main(argv) == 0
    finally:
        get_reusable_executor().shutdown(wait=True)
    output = "".join(capfd.readouterr())
    assert "Joblib.Parallel(n_jobs=2" in output and "is launching 2 jobs" in output
    for job_dir, summary in sweep_jobs(sweep_dir, "JoblibLauncher"):
        assert 0.0 <= summary["eval"]["coverage"] <= 1.0
        assert [row["iteration"] for row in read_metrics(job_dir / "metrics.csv")] == [1, 2]
        assert (job_dir / "config.yaml").is_file()
        # the tracker groups a sweep's runs by its directory
        assert f"group: {sweep_dir}" in (job_dir / "config.yaml").read_text()


def test_local_preset_is_joblib_with_two_jobs() -> None:
    launcher = launcher_config("local")
    assert launcher._target_.endswith("JoblibLauncher")
    assert launcher.n_jobs == 2 and launcher.prefer == "processes"


@pytest.mark.parametrize("name,plugin", [("slurm", "submitit_slurm"), ("ray_cluster", "ray")])
def test_cluster_presets_name_their_plugin(name: str, plugin: str) -> None:
    """Without the plugin installed the preset stops naming the plugin's config it needs; with
    it, the preset composes (cluster users install hydra-submitit-launcher / hydra-ray-launcher).
    """
    try:
        launcher = launcher_config(name)
    except MissingConfigException as error:
        assert f"hydra/launcher/{plugin}" in str(error)
        return
    if name == "slurm":
        assert launcher.gpus_per_node == 1 and launcher.cpus_per_task == 8
    else:
        assert launcher.ray.init.address == "auto" and launcher.ray.init.object_store_memory is None
        assert (launcher.ray.remote.num_cpus, launcher.ray.remote.num_gpus) == (1, 0)


def test_submitit_local_runs_a_sweep_as_a_slurm_job_array_would(tmp_path: Path) -> None:
    """The Slurm path end to end without a cluster: the same plugin (hydra-submitit-launcher)
    with its ``submitit_local`` executor runs each job in its own submitted process."""
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    sweep_dir = tmp_path / "sweep"
    argv = ["train", "-m", "hydra/launcher=submitit_local", *SWEEP, f"hydra.sweep.dir={sweep_dir}"]
    assert main(argv) == 0
    sweep_jobs(sweep_dir, "LocalLauncher")
    # submitit keeps each job's logs beside the sweep
    assert any((sweep_dir / ".submitit").iterdir())
