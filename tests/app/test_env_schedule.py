"""``env_schedule``: a curriculum of env sizes in one run (the grid, the pattern, the team)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from phalanx.config import compose, phase_config
from phalanx.evaluation import evaluate_run
from phalanx.outputs import read_metrics
from phalanx.train import resume, setup, train

#: 8x8 with 4 agents for 2 iterations, then 10x10 with 6 agents and 12-step episodes, with
#: more updates per batch.
GROW = (
    "env_schedule=[{from_frames:40,env:{height:10,width:10,n_landmarks:6,max_steps:12},"
    "updates_per_batch:3}]"
)


def test_a_run_grows_its_grid_and_team_and_its_networks_keep_their_size(tmp_path: Path, tiny):
    overrides = [*tiny["formation"], GROW, "train.total_frames=88"]
    summary = train(compose(overrides), tmp_path / "run")
    rows = read_metrics(tmp_path / "run" / "metrics.csv")
    assert [row["frames"] for row in rows] == [20, 40, 64, 88]  # 2 x 10, then 2 x 12 steps
    agents = [round(row["perf/agent_steps_per_s"] / row["perf/fps"]) for row in rows]
    assert agents == [4, 4, 6, 6]
    cfg = compose(overrides)
    assert phase_config(cfg, 0).env.height == 8 and phase_config(cfg, 40).env.height == 10
    assert phase_config(cfg, None).algo.updates_per_batch == 3
    # the final evaluation and ``phalanx evaluate`` play the last phase's env
    assert summary["eval"]["steps"] <= 12
    assert evaluate_run(tmp_path / "run")["coverage"] == summary["eval"]["coverage"]
    # the per-agent networks were built for the first env's 4 agents and serve 6
    run = setup(cfg, tmp_path / "setup")
    run.collector.shutdown()
    assert run.learners["team0"].net.n_agents == 4
    assert len(run.env.group_map["team0"]) == 4
    assert len(run.eval_env.group_map["team0"]) == 6


def test_a_stopped_curriculum_resumes_in_its_phase(tmp_path: Path, tiny):
    overrides = [*tiny["formation"], GROW, "train.total_frames=88"]
    whole = train(compose(overrides), tmp_path / "whole")
    stopped = tmp_path / "stopped"
    train(compose([*overrides, "train.stop_after_iterations=3"]), stopped)
    resumed = resume(stopped, ["train.stop_after_iterations=null"])
    assert resumed["frames"] == whole["frames"] == 88
    saved = json.loads((stopped / "summary.json").read_text())
    assert saved["eval"]["coverage"] == pytest.approx(whole["eval"]["coverage"])


@pytest.mark.parametrize(
    ("schedule", "message"),
    [
        ("[{from_frames:40,env:{view_radius:2}}]", "cannot set view_radius"),
        ("[{from_frames:0,env:{height:10}}]", "from_frames must be above"),
        ("[{from_frames:400,env:{height:10}}]", "below train.total_frames"),
        ("[{from_frames:40,env:{height:10},updates_per_batch:0}]", "must be positive"),
        # an impossible middle phase is refused before training, not when it is reached
        (
            "[{from_frames:40,env:{height:2,width:2,n_landmarks:9}},"
            "{from_frames:60,env:{height:10,width:10}}]",
            r"env_schedule\[0\]: ",
        ),
    ],
)
def test_bad_phases_are_one_sentence(tiny, schedule, message):
    with pytest.raises(ValueError, match=message):
        setup(compose([*tiny["formation"], f"env_schedule={schedule}"]), None)


def test_a_team_memory_cannot_grow_its_team(tmp_path: Path, tiny):
    overrides = [item for item in tiny["formation"] if item != "algo=mapf_dqn"]
    with pytest.raises(ValueError, match="changes the team size"):
        setup(compose([*overrides, "algo=centralized", GROW]), tmp_path / "run")
    assert not (tmp_path / "run").exists()
    # the same learner may grow the grid with its team as it is
    same_team = "env_schedule=[{from_frames:40,env:{height:10,width:10}}]"
    run = setup(compose([*overrides, "algo=centralized", same_team]), tmp_path / "grid")
    run.collector.shutdown()
    assert OmegaConf.select(run.cfg, "env_schedule")[0].env.height == 10
