"""CTDT is evaluated as the thesis tests it (section 4.4.2): each agent its own copy of the
joint network with a fine-tuned head, not the joint network; evaluating leaves training as it
was."""

from __future__ import annotations

from pathlib import Path

import pytest
from phalanx.modules.ctdt import DecentralizedQNet

from phalanx.config import compose
from phalanx.evaluation import evaluate_run
from phalanx.outputs import read_metrics
from phalanx.teams import joint_policy
from phalanx.train import setup


def ctdt(tiny) -> list[str]:
    return [*(item for item in tiny["battle"] if item != "algo=ddqn"), "algo=ctdt"]


def test_evaluations_play_the_decentralized_test_phase(tmp_path: Path, tiny) -> None:
    run = setup(compose([*ctdt(tiny), "algo.finetune_steps=2"]), tmp_path / "run")
    run.collector.shutdown()
    training = joint_policy(run.learners, explore=True, env=run.env)
    batch = run.env.rollout(5, training)
    for learner in run.learners.values():
        learner.extend(batch)
    evaluation = joint_policy(run.learners, explore=False, env=run.eval_env)
    # each team plays its agents' copies with fine-tuned heads, not the joint network
    copies = [module for module in evaluation.modules() if isinstance(module, DecentralizedQNet)]
    assert len(copies) == 2
    assert not any(isinstance(module, DecentralizedQNet) for module in training.modules())


def test_the_joint_network_can_be_evaluated_as_a_diagnostic(tmp_path: Path, tiny) -> None:
    overrides = [*ctdt(tiny), "algo.finetune_steps=2", "algo.evaluate_with=joint"]
    run = setup(compose(overrides), tmp_path / "run")
    run.collector.shutdown()
    evaluation = joint_policy(run.learners, explore=False, env=run.eval_env)
    assert not any(isinstance(module, DecentralizedQNet) for module in evaluation.modules())
    with pytest.raises(ValueError, match="evaluate_with must be one of"):
        setup(compose([*ctdt(tiny), "algo.evaluate_with=both"]), tmp_path / "bad")


def test_evaluating_does_not_change_the_training_run(tmp_path: Path, tiny) -> None:
    rows = []
    for every in (1, 1000):
        overrides = [*ctdt(tiny), "algo.finetune_steps=3", f"eval.every={every}"]
        tiny["train"](tmp_path / f"every{every}", overrides)
        rows.append(read_metrics(tmp_path / f"every{every}" / "metrics.csv"))
    trained = [row for row in rows[1] if "train/red/td_loss" in row]
    assert trained  # the learner updated
    for often, never in zip(*rows, strict=True):
        keys = [key for key in never if key.startswith("train/")]
        assert {key: often.get(key) for key in keys} == {key: never[key] for key in keys}


def test_a_ctdt_run_without_its_memory_cannot_be_tested(tmp_path: Path, tiny) -> None:
    tiny["train"](tmp_path / "run", [*ctdt(tiny), "train.final_replay=false"])
    with pytest.raises(ValueError, match="replay memory, and this one is empty"):
        evaluate_run(tmp_path / "run")
