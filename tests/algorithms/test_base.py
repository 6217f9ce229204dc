"""The Algorithm base: a checkpoint holds only the filled part of the replay memory, and a
learner restored from it continues exactly and keeps its whole capacity."""

import io

import pytest
import torch
from phalanx.collectors import make_collector
from phalanx.envs.formation import FormationEnv

from phalanx.algorithms import ALGOS


def _learner(kind: str):
    config = ALGOS["mapf_dqn"](hidden_sizes=[8], learning_starts=1)
    config.buffer.capacity, config.buffer.batch_size, config.buffer.kind = 5000, 4, kind
    env = FormationEnv(num_envs=2, height=8, width=8, n_landmarks=3, view_radius=1, max_steps=6)
    return config.build(env=env, group="team0"), env


@pytest.mark.parametrize("kind", ["prioritized", "uniform"])
def test_checkpoint_holds_the_filled_rows_and_resumes_exactly(kind):
    learner, env = _learner(kind)
    collector = make_collector(
        env=env, policy=learner.policy(explore=True), frames_per_batch=12, total_frames=24
    )
    for batch in collector:
        learner.extend(batch)
        learner.update(12)
    collector.shutdown()
    whole, trimmed = io.BytesIO(), io.BytesIO()
    torch.save(learner.buffer.state_dict(), whole)
    torch.save(learner.state_dict(), trimmed)
    assert trimmed.tell() < whole.tell() / 4
    restored, _ = _learner(kind)
    trimmed.seek(0)
    restored.load_state_dict(torch.load(trimmed, weights_only=False))
    assert len(restored.buffer) == len(learner.buffer)
    assert restored.buffer._storage._storage.shape[0] == 5000
    torch.manual_seed(0)
    expected = learner.update(24)
    torch.manual_seed(0)
    assert restored.update(24)["train/td_loss"] == expected["train/td_loss"]
    restored.extend(env.rollout(6, restored.policy(explore=True), break_when_any_done=False))
    assert len(restored.buffer) > len(learner.buffer)


def test_unwrapped_stops_at_envs_that_answer_every_attribute():
    """torchrl's ParallelEnv answers any attribute (``base_env`` too) from its workers: only
    transformed envs are unwrapped, so such an env is returned, not looped on forever."""
    from phalanx.envs.formation import FormationEnv
    from torchrl.envs import StepCounter, TransformedEnv

    from phalanx.algorithms.base import unwrapped

    class AnswersEverything:
        def __getattr__(self, name):
            return lambda *args: None

    batched = AnswersEverything()
    assert unwrapped(batched) is batched
    base = FormationEnv(num_envs=1, height=5, width=5, n_landmarks=2, view_radius=1, max_steps=4)
    inner = TransformedEnv(base, StepCounter())
    assert unwrapped(TransformedEnv(inner, StepCounter(), auto_unwrap=False)) is base
