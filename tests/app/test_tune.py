"""``bench/tune.py``: the same number of candidates for every learner, scored on validation
episodes of the training distribution (never the zero-shot shapes), the best mean selected."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
import tune  # noqa: E402  (the bench script under test)


def test_every_learner_has_a_space_of_the_same_size() -> None:
    spaces = yaml.safe_load(tune.SPACES.read_text())["spaces"]
    sizes = {algo: len(tune.candidates(space)) for algo, space in spaces.items()}
    assert set(sizes) >= {"mapf_dqn", "centralized", "maddpg", "ddqn"}
    assert len(set(sizes.values())) == 1


def test_tuning_scores_candidates_on_validation_episodes_and_keeps_the_best(
    tmp_path: Path, tiny
) -> None:
    extra = [item for item in tiny["formation"] if not item.startswith("algo=")]
    spaces = {"ddqn": {"algo.lr": [0.0001, 0.001]}, "mapf_dqn": {"algo.lr": [0.0001, 0.001]}}
    results = tune.tune(["ddqn", "mapf_dqn"], [0], extra, tmp_path, spaces)
    for algo in ("ddqn", "mapf_dqn"):
        table = results[algo]["candidates"]
        assert [row["values"] for row in table] == [{"algo.lr": 0.0001}, {"algo.lr": 0.001}]
        best = max(row["validation"]["mean"] for row in table)
        assert results[algo]["selected"]["validation"]["mean"] == best
        for row in table:
            run = tmp_path / algo / f"{tune.label(row['values'])}_s0"
            config = (run / "config.yaml").read_text()
            assert f"seed_offset: {tune.VALIDATION_OFFSET}" in config
            assert not list(run.glob("eval_*.json"))  # no test shape was played
            recorded = (run / ".hydra" / "overrides.yaml").read_text()
            assert f"eval.seed_offset={tune.VALIDATION_OFFSET}" in recorded
    with pytest.raises(ValueError, match="differ in size"):
        tune.tune(["ddqn", "mapf_dqn"], [0], extra, tmp_path, {**spaces, "ddqn": {"algo.lr": [1]}})


def test_a_stopped_tuning_goes_on_from_the_runs_it_kept(tmp_path: Path, tiny, monkeypatch) -> None:
    extra = [item for item in tiny["formation"] if not item.startswith("algo=")]
    spaces = {"ddqn": {"algo.lr": [0.0001, 0.001]}}
    first = tune.tune(["ddqn"], [0], extra, tmp_path, spaces)
    # one run lost its summary, as if killed after its last checkpoint: it resumes from the
    # checkpoint, the other is read back, and nothing is trained from scratch
    (tmp_path / "ddqn" / "lr=0.001_s0" / "summary.json").unlink()
    # ... before the overrides were written: the resumed run records them too
    (tmp_path / "ddqn" / "lr=0.001_s0" / ".hydra" / "overrides.yaml").unlink()
    real_resume, resumed = tune.resume, []

    def resume(run_dir):
        resumed.append(run_dir.name)
        return real_resume(run_dir)

    monkeypatch.setattr(tune, "train", lambda *args: pytest.fail("trained a kept run again"))
    monkeypatch.setattr(tune, "resume", resume)
    again = tune.tune(["ddqn"], [0], extra, tmp_path, spaces)
    assert resumed == ["lr=0.001_s0"]
    assert again == first
    recorded = (tmp_path / "ddqn" / "lr=0.001_s0" / ".hydra" / "overrides.yaml").read_text()
    assert "algo.lr=0.001" in recorded and "seed=0" in recorded
