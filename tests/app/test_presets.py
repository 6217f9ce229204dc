"""Experiment presets: values for every run, then ``sections`` for some envs and algorithms, then
the command line; and where each value came from (``config.yaml``, ``--cfg job``)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from omegaconf import OmegaConf
from phalanx.envs.configs import ENVS

from phalanx.algorithms import ALGOS
from phalanx.config import (
    CONFIG_DIR,
    annotated_yaml,
    compose,
    compose_with_sources,
    family_names,
    phase_config,
    read_sources,
    section_applies,
    to_saved,
    validate,
)
from phalanx.train import batch_frames

EXPERIMENTS = sorted(path.stem for path in (CONFIG_DIR / "experiment").glob("*.yaml"))
BATTLE_Q = ["dqn", "ddqn", "dueling_dqn", "dueling_ddqn"]


@pytest.mark.parametrize("algo", BATTLE_Q)
def test_quick_battle_learners_get_the_battle_settings(algo: str) -> None:
    battle = compose(["experiment=quick", "env=battle", f"algo={algo}"])
    formation = compose(["experiment=quick", "env=formation", f"algo={algo}"])
    assert (battle.algo.updates_per_batch, battle.algo.lr) == (100, 0.0005)
    assert battle.algo.target_update_interval == 500
    assert battle.algo.exploration.anneal_frames == 160_000
    # on formation ddqn replays as mapf_dqn does (test_config.py holds it there), at the rate
    # its own search picked
    updates, lr = (240, 0.0005) if algo == "ddqn" else (20, 0.0001)
    assert (formation.algo.updates_per_batch, formation.algo.lr) == (updates, lr)
    assert formation.algo.exploration.anneal_frames == formation.train.total_frames // 2


def test_command_line_wins_over_every_section() -> None:
    cfg, sources = compose_with_sources(["env=battle", "algo=dueling_ddqn", "algo.lr=0.003"])
    assert cfg.algo.lr == 0.003 and sources["algo.lr"] == "command line"
    assert sources["algo.updates_per_batch"] == (
        "experiment/quick.yaml [env=battle, algo=dqn|ddqn|dueling_dqn|dueling_ddqn|ctdt]"
    )
    assert sources["eval.final_episodes"] == "experiment/quick.yaml"
    assert "algo.gamma" not in sources  # the schema's default


@pytest.mark.parametrize("experiment", EXPERIMENTS)
@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_every_preset_composes_with_every_algorithm(experiment: str, algo: str) -> None:
    cfg = compose([f"experiment={experiment}", f"algo={algo}"])
    OmegaConf.resolve(cfg)
    validate(cfg)
    assert cfg.preset == experiment and list(cfg.sections) == []


def test_the_default_run_has_three_sources_schema_preset_command_line() -> None:
    _, sources = compose_with_sources(["seed=3"])
    assert set(sources.values()) <= {
        "command line",
        "experiment/quick.yaml",
        "experiment/quick.yaml [env=formation]",
        "experiment/quick.yaml [family=dqn]",
        "experiment/quick.yaml [env=formation, family=dqn|maddpg]",
        "experiment/quick.yaml [algo=mapf_dqn]",
    }
    assert sources["seed"] == "command line"
    assert sources["algo.target_update_interval"] == "experiment/quick.yaml [algo=mapf_dqn]"


@pytest.mark.parametrize("experiment", EXPERIMENTS)
@pytest.mark.parametrize("algo", ["mapf_dqn", "centralized", "dqn", "maddpg", "random"])
def test_no_preset_gives_an_assist_unless_the_command_line_asks(experiment: str, algo: str):
    assert compose([f"experiment={experiment}", f"algo={algo}"]).assist == "none"
    asked = compose([f"experiment={experiment}", f"algo={algo}", "assist=search"])
    assert asked.assist == "search"


def test_family_is_an_algorithm_and_the_ones_derived_from_it() -> None:
    assert family_names("mapf_dqn") == ["mapf_dqn", "dqn"]
    assert family_names("maddpg") == ["maddpg"]
    assert section_applies({"family": "dqn"}, "formation", "centralized")
    assert not section_applies({"family": "dqn"}, "formation", "maddpg")
    assert section_applies({"env": ["battle", "formation"], "algo": "ddqn"}, "battle", "ddqn")
    assert not section_applies({"env": "battle", "algo": "ddqn"}, "formation", "ddqn")


@pytest.mark.parametrize(
    "when, message",
    [({"envs": "battle"}, "has key 'envs'"), ({"algo": "mapf_dq"}, r"names algo \['mapf_dq'\]")],
)
def test_a_section_naming_nothing_known_is_an_error(when: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        section_applies(when, "formation", "dqn")


def test_sources_survive_the_saved_config(tmp_path) -> None:
    cfg, sources = compose_with_sources(["env=battle", "algo=ddqn", "algo.lr=0.002"])
    path = tmp_path / "config.yaml"
    path.write_text(annotated_yaml(to_saved(cfg, env_name="battle", algo_name="ddqn"), sources))
    assert read_sources(path) == sources
    assert OmegaConf.load(path).algo.lr == 0.002


@pytest.mark.parametrize("group, registry", [("env", ENVS), ("algo", ALGOS)])
def test_group_files_hold_the_schema_defaults(group: str, registry: dict) -> None:
    """A group file restates its dataclass's defaults, so it is no source of its own."""
    for name, schema in registry.items():
        values = OmegaConf.load(CONFIG_DIR / group / f"{name}.yaml")
        assert list(values.pop("defaults")) == [f"{name}_config", "_self_"]
        defaults = OmegaConf.to_container(OmegaConf.structured(schema))
        assert OmegaConf.to_container(values) == {key: defaults[key] for key in values}, (
            f"{group}/{name}.yaml differs from {schema.__name__}"
        )
        assert set(values) <= {field.name for field in dataclasses.fields(schema)}


def test_runs_saved_with_the_assist_as_an_algorithm_option_still_load() -> None:
    from phalanx.config import assist_from_algo, assist_override, load

    old = {"algo": {"lr": 0.1, "exploration": {"kind": "linear", "empty_view": "search"}}}
    assert assist_from_algo(old) == {
        "algo": {"lr": 0.1, "exploration": {"kind": "linear"}},
        "assist": "search",
    }
    assert assist_from_algo({"algo": {"search": True}}) == {
        "algo": {"reachable_only": True},
        "assist": "search",
    }
    assert assist_override("algo.exploration.empty_view", "policy") == [("assist", "none")]
    assert assist_override("seed", "2") == [("seed", "2")]
    results = Path(__file__).resolve().parents[2] / "results"
    archived = sorted(results.glob("*/*/config.yaml"))
    assert archived and {load(path).assist for path in archived} >= {"none", "search"}


def _optimizer_steps(cfg) -> tuple[int, int]:
    """``(optimizer steps, frames)`` of a whole run of ``cfg``: one batch per iteration, each
    followed by ``algo.updates_per_batch`` steps of the ``env_schedule`` phase it is in."""
    steps = frames = 0
    while frames < cfg.train.total_frames:
        phased = phase_config(cfg, frames)
        frames += batch_frames(cfg, OmegaConf.to_object(phased.env))
        steps += phased.algo.updates_per_batch
    return steps, frames


PRESET_ENVS = [(name, None) for name in EXPERIMENTS if name != "quick"] + [
    ("quick", env) for env in sorted(ENVS)
]
LEARNERS = sorted(name for name in ALGOS if name not in ("greedy", "random", "scripted"))


@pytest.mark.parametrize(("experiment", "env"), PRESET_ENVS)
@pytest.mark.parametrize("algo", LEARNERS)
def test_every_preset_trains_every_learner(experiment: str, env: str | None, algo: str) -> None:
    """No preset leaves a learner at the schema's defaults where they cannot train in its budget:
    at least one optimizer step per 200 collected frames, a target network refreshed at least 5
    times, exploration and the prioritized memory's correction annealed within the run."""
    cfg = compose([f"experiment={experiment}", f"algo={algo}", *([f"env={env}"] if env else [])])
    OmegaConf.resolve(cfg)
    steps, frames = _optimizer_steps(cfg)
    assert steps * 200 >= frames, (steps, frames)
    assert steps >= 5 * cfg.algo.target_update_interval, (steps, cfg.algo.target_update_interval)
    # exploration reaches its floor, and a prioritized memory's correction its full weight
    assert cfg.algo.exploration.anneal_frames <= cfg.train.total_frames
    if cfg.algo.buffer.kind == "prioritized":
        assert cfg.algo.buffer.beta_frames <= cfg.train.total_frames


@pytest.mark.parametrize("experiment", ["thesis_ch3", "thesis_ch4", "thesis_ch5"])
@pytest.mark.parametrize("algo", ["mapf_dqn", "ddqn", "ctdt", "centralized", "maddpg"])
def test_thesis_presets_update_after_every_timestep(experiment: str, algo: str) -> None:
    """The thesis updates the online network after every timestep and its target every 10,000:
    one optimizer step per collected frame, whatever the batch."""
    for batch in (None, 320):
        extra = [f"collector.frames_per_batch={batch}"] if batch else []
        cfg = compose([f"experiment={experiment}", f"algo={algo}", *extra])
        OmegaConf.resolve(cfg)
        assert (
            cfg.algo.updates_per_batch
            == cfg.collector.frames_per_batch
            == (batch or 100 * cfg.collector.num_envs)
        )
        if algo != "maddpg":
            assert cfg.algo.target_update_interval == 10_000
