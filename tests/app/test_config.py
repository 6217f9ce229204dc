"""Every registered config composes; bad overrides stop with one clear sentence."""

from __future__ import annotations

import dataclasses
import importlib.util
import os
import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf
from phalanx.envs.configs import ENVS, BattleConfig, FormationConfig

from phalanx.algorithms import ALGOS
from phalanx.cli import main
from phalanx.config import CONFIG_DIR, compose, load, schema_name, to_saved, validate

#: the smallest size of each registered env (building it must take well under a second).
TINY_ENVS = {
    "formation": ["env.height=8", "env.width=8", "env.n_landmarks=4", "env.view_radius=1"],
    "battle": ["env.height=10", "env.width=10", "env.n_per_team=2", "env.view_radius=1"],
    "magent2_battle": ["env.map_size=12", "env.max_cycles=5"],
    "vmas": ["env.n_agents=2", "env.max_steps=5"],
    "pettingzoo": ["env.max_steps=5"],
}
EXPERIMENTS = sorted(path.stem for path in (CONFIG_DIR / "experiment").glob("*.yaml"))


def test_every_registered_env_has_tiny_sizes() -> None:
    assert set(TINY_ENVS) == set(ENVS)


@pytest.mark.parametrize("algo", sorted(ALGOS))
@pytest.mark.parametrize("env", sorted(ENVS))
def test_every_env_algo_pair_composes(env: str, algo: str) -> None:
    if env == "magent2_battle":
        pytest.importorskip("magent2")
    cfg = compose([f"env={env}", f"algo={algo}", *TINY_ENVS[env]])
    validate(cfg)
    assert schema_name(cfg.env, ENVS) == env
    assert schema_name(cfg.algo, ALGOS) == algo
    built = OmegaConf.to_object(cfg.env).build(num_envs=1, device="cpu", seed=0)
    if not OmegaConf.to_object(cfg.algo).supports_env(built):
        pytest.skip(f"algo={algo} does not support env={env}")
    assert isinstance(OmegaConf.to_object(cfg.algo), ALGOS[algo])


@pytest.mark.parametrize("experiment", EXPERIMENTS)
@pytest.mark.parametrize("algo", ["mapf_dqn", "ddqn", "random"])
def test_every_experiment_composes(experiment: str, algo: str) -> None:
    cfg = compose([f"experiment={experiment}", f"algo={algo}"])
    OmegaConf.resolve(cfg)
    validate(cfg)
    assert cfg.train.total_frames > 0


def test_quick_is_specialized_per_env_and_algo() -> None:
    formation = compose(["experiment=quick", "env=formation"])
    battle = compose(["experiment=quick", "env=battle"])
    assert formation.env.height == 24 and battle.env.n_per_team == 12
    assert battle.train.total_frames != formation.train.total_frames
    assert formation.algo.exploration.anneal_frames == formation.train.total_frames // 2
    assert "lr" not in compose(["experiment=quick", "algo=random"]).algo


@pytest.mark.parametrize("algo", ["centralized", "maddpg", "ddqn"])
def test_quick_formation_learners_replay_alike(algo: str) -> None:
    """The chapter-5 comparison's learners draw as many agent transitions per collected one
    (``train/replay_ratio``) as ``mapf_dqn`` under the quick preset, 30 agents."""

    def drawn_per_batch(name: str) -> float:
        cfg = compose(["experiment=quick", "env=formation", f"algo={name}"])
        OmegaConf.resolve(cfg)
        env = OmegaConf.to_object(cfg.env).build(num_envs=1, device="cpu", seed=0)
        learner = OmegaConf.to_object(cfg.algo).build(env=env, group="team0")
        return learner.updates_per_batch * learner.agent_samples_per_update

    assert drawn_per_batch(algo) == pytest.approx(drawn_per_batch("mapf_dqn"), rel=0.1)


def test_quick_formation_gives_every_method_the_same_assist() -> None:
    """No method of the chapter-5 comparison gets hand-written help the others lack."""
    algos = ["mapf_dqn", "ddqn", "centralized", "maddpg", "greedy", "random"]
    assists = {compose(["experiment=quick", "env=formation", f"algo={a}"]).assist for a in algos}
    assert assists == {"none"}


def test_quick_formation_ddqn_is_mapf_dqn_with_one_shared_net() -> None:
    """``ddqn`` against ``mapf_dqn`` on formation: the per-agent nets and the averaged target
    differ, and the values each learner's own equal search picked (rate, target pace); the
    learner's other values are the same."""

    def values(name: str) -> dict:
        algo = compose(["experiment=quick", "env=formation", f"algo={name}"]).algo
        keys = ["gamma", "n_step", "double_dqn", "dueling", "trunk"]
        return {
            **{key: algo[key] for key in keys},
            "buffer": (algo.buffer.kind, algo.buffer.capacity, algo.buffer.alpha),
            "exploration": (algo.exploration.kind, list(algo.exploration["values"])),
        }

    assert values("ddqn") == values("mapf_dqn")


def test_saved_config_round_trips(tmp_path: Path) -> None:
    cfg = compose(["env=battle", "algo=ddqn", "env.view_radius=4"])
    OmegaConf.save(to_saved(cfg, env_name="battle", algo_name="ddqn"), tmp_path / "config.yaml")
    loaded = load(tmp_path / "config.yaml")
    assert OmegaConf.get_type(loaded.env) is BattleConfig
    assert loaded.env.view_radius == 4 and loaded.algo.double_dqn
    with pytest.raises(Exception, match="heigth"):
        loaded.env.heigth = 3


@pytest.mark.parametrize("env", sorted(ENVS))
def test_env_configs_load_from_their_yaml(env: str) -> None:
    config = ENVS[env].from_yaml()
    assert isinstance(config, ENVS[env])
    values = OmegaConf.load(CONFIG_DIR / "env" / f"{env}.yaml")
    assert list(values.pop("defaults")) == [f"{env}_config", "_self_"]
    assert set(values) == {field.name for field in dataclasses.fields(config)}


def test_env_config_from_a_yaml_file(tmp_path: Path) -> None:
    (tmp_path / "mine.yaml").write_text("height: 9\nwidth: 11\n")
    assert (FormationConfig.from_yaml(tmp_path / "mine.yaml").height, 11) == (9, 11)
    (tmp_path / "typo.yaml").write_text("heigth: 9\n")
    with pytest.raises(Exception, match="heigth"):
        FormationConfig.from_yaml(tmp_path / "typo.yaml")


def test_python_configs_check_values() -> None:
    with pytest.raises(ValueError, match=r"env.height .* got 0"):
        FormationConfig(height=0)
    with pytest.raises(ValueError, match="obstacle_density"):
        BattleConfig(obstacle_density=1.5)
    with pytest.raises(ValueError, match="unknown entries \\['kil'\\]"):
        BattleConfig(rewards={"kil": 1.0}).build(num_envs=1, device="cpu", seed=0)


@pytest.mark.parametrize(
    ("overrides", "named"),
    [
        (["env.heigth=3"], "env.heigth"),
        (["env.height=abc"], "abc"),
        (["env.height=0"], "env.height"),
        (["env=battle", "env.height=10", "env.width=10", "env.n_per_team=100"], "n_per_team=100"),
        (["algo=nope"], "algo/nope"),
        (["device=tpu"], "tpu"),
        (["train.checkpoint_every=0"], "train.checkpoint_every"),
        (["-m", "seed=0,1", "env.view_radius=2,x"], "env.view_radius=x"),
        (["logger.backend=wandb_typo"], "wandb_typo"),
        (["env=formation", "env.history=false", "algo.recurrent=true"], "env.history=true"),
        (["env=battle", "algo=ctdt", "algo.recurrent=true"], "mode 'joint'"),
        (["env=formation", "env.history=true", "env.history_frames=1"], "history_frames"),
        (["env.height=12", "env.width=12", "env.n_landmarks=200"], "(env.n_landmarks)"),
        (["env.height=12", "env.width=12", "env.n_agents=200"], "n_agents=200"),
        (["collector.num_envs=8", "collector.num_workers=3"], "num_workers must be a positive"),
        (["env=battle", "opponent=self+scripted", "collector.num_workers=2"], "opponent mix"),
        (["collector.backend=slurm"], "collector.backend must be 'local' or 'ray', got 'slurm'"),
        pytest.param(
            ["collector.backend=ray"],
            "collector.backend=ray needs Ray",
            marks=pytest.mark.skipif(
                importlib.util.find_spec("ray") is not None, reason="Ray is installed here"
            ),
        ),
    ],
)
def test_bad_overrides_stop_with_one_line(overrides, named, capsys) -> None:
    assert main(["train", *overrides]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("phalanx train: error:") and named in lines[0]
    assert "Traceback" not in captured.err


def test_unknown_command_and_usage(capsys) -> None:
    assert main(["trian"]) == 2
    assert "unknown command 'trian'" in capsys.readouterr().err
    assert main(["--help"]) == 0
    assert "phalanx evaluate <run_dir>" in capsys.readouterr().out


def test_the_cli_lets_idle_openmp_threads_sleep_unless_told(monkeypatch):
    from phalanx import cli

    monkeypatch.delenv("OMP_WAIT_POLICY", raising=False)
    cli.prefer_passive_threads()  # torch is loaded in this process: too late to count
    assert "OMP_WAIT_POLICY" not in os.environ
    monkeypatch.delitem(sys.modules, "torch")
    cli.prefer_passive_threads()
    assert os.environ["OMP_WAIT_POLICY"] == "PASSIVE"
    monkeypatch.setenv("OMP_WAIT_POLICY", "ACTIVE")
    cli.prefer_passive_threads()
    assert os.environ["OMP_WAIT_POLICY"] == "ACTIVE"
