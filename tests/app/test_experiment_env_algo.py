"""``experiment_env_algo/<experiment>_<env>_<algo>.yaml`` specializes a preset for one pair."""

from __future__ import annotations

import pytest
from omegaconf import OmegaConf
from phalanx.envs.configs import ENVS

from phalanx.config import CONFIG_DIR, compose, validate

PAIR_FILES = sorted(path.stem for path in (CONFIG_DIR / "experiment_env_algo").glob("*.yaml"))


@pytest.mark.parametrize("algo", ["dqn", "ddqn", "dueling_dqn", "dueling_ddqn"])
def test_quick_battle_learners_get_the_battle_settings(algo: str) -> None:
    battle = compose(["experiment=quick", "env=battle", f"algo={algo}"])
    formation = compose(["experiment=quick", "env=formation", f"algo={algo}"])
    assert (battle.algo.updates_per_batch, battle.algo.lr) == (100, 0.0005)
    assert battle.algo.target_update_interval == 500
    assert battle.algo.exploration.anneal_frames == 160_000
    assert (formation.algo.updates_per_batch, formation.algo.lr) == (20, 0.0001)
    assert formation.algo.exploration.anneal_frames == formation.train.total_frames // 2


def test_pair_file_wins_over_experiment_algo_and_command_line_wins_over_both() -> None:
    cfg = compose(["env=battle", "algo=dueling_ddqn", "algo.updates_per_batch=7"])
    assert cfg.algo.updates_per_batch == 7


@pytest.mark.parametrize("stem", PAIR_FILES)
def test_every_pair_file_composes(stem: str) -> None:
    experiment, rest = stem.split("_", 1)
    env = max((name for name in ENVS if rest.startswith(f"{name}_")), key=len)
    algo = rest.removeprefix(f"{env}_")
    cfg = compose([f"experiment={experiment}", f"env={env}", f"algo={algo}"])
    OmegaConf.resolve(cfg)
    validate(cfg)


Q_LEARNERS = ["mapf_dqn", "centralized", "dqn", "ddqn", "dueling_dqn", "dueling_ddqn"]


@pytest.mark.parametrize("algo", Q_LEARNERS)
def test_quick_formation_q_learners_explore_when_nothing_is_in_view(algo: str) -> None:
    # the main job (mapf_dqn) also explores when what it sees is cut off within its view, and
    # walks the paths its memory of the episode plans
    expected = "search" if algo == "mapf_dqn" else "explore"
    assert compose(["env=formation", f"algo={algo}"]).algo.exploration.empty_view == expected
    assert compose(["env=battle", f"algo={algo}"]).algo.exploration.empty_view == "policy"
    off = compose(["env=formation", f"algo={algo}", "algo.exploration.empty_view=policy"])
    assert off.algo.exploration.empty_view == "policy"


def test_maddpg_keeps_its_own_exploration_on_quick_formation() -> None:
    assert compose(["env=formation", "algo=maddpg"]).algo.exploration.empty_view == "policy"
