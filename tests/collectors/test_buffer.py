"""Replay memories: the prioritized buffer loads torchrl's C++ extension and really prioritizes."""

import pytest
import torch
import torchrl._torchrl
from phalanx.collectors import BufferConfig, make_buffer
from tensordict import TensorDict
from torchrl.data import LazyMemmapStorage, LazyTensorStorage, TensorDictPrioritizedReplayBuffer


def test_cpp_extension_loads():
    """The prioritized sampler's segment trees come from torchrl's C++ extension."""
    assert hasattr(torchrl._torchrl, "SumSegmentTreeFp32")


def transitions(n):
    return TensorDict(
        {
            "observation": torch.randint(0, 2, (n, 2, 3, 3), dtype=torch.uint8),
            "value": torch.arange(n),
        },
        batch_size=[n],
    )


def sampled_share(buffer, wanted, draws=20):
    hits = sum((buffer.sample()["value"] == wanted).float().mean() for _ in range(draws))
    return float(hits / draws)


def test_prioritized_buffer_builds_and_follows_priorities():
    generator = torch.Generator().manual_seed(0)
    buffer = make_buffer(
        kind="prioritized",
        capacity=100,
        batch_size=64,
        alpha=1.0,
        beta=0.5,
        eps=1e-6,
        generator=generator,
    )
    assert isinstance(buffer, TensorDictPrioritizedReplayBuffer)
    buffer.extend(transitions(50))
    before = sampled_share(buffer, 7)
    priority = torch.full((50,), 1e-3)
    priority[7] = 10.0
    buffer.update_priority(torch.arange(50), priority)
    after = sampled_share(buffer, 7)
    assert before < 0.1 and after > 0.9
    priority = torch.full((50,), 0.02)
    priority[7] = 1.0
    buffer.update_priority(torch.arange(50), priority)
    sample = buffer.sample()
    assert sample["observation"].dtype == torch.uint8
    weight = sample["priority_weight"]
    assert weight[sample["value"] == 7].max() < weight[sample["value"] != 7].min()


def test_beta_is_settable_for_annealing():
    buffer = make_buffer(kind="prioritized", capacity=10, batch_size=4)
    buffer.sampler.beta = 1.0
    assert buffer.sampler.beta == 1.0
    schedule = BufferConfig(beta=0.4, beta_frames=100).beta_schedule()
    assert schedule(0) == pytest.approx(0.4) and schedule(50) == pytest.approx(0.7)
    assert schedule(1000) == pytest.approx(1.0)


def test_storage_choice_and_uniform_kind(tmp_path):
    assert isinstance(
        make_buffer(kind="uniform", capacity=10, batch_size=2).storage, LazyTensorStorage
    )
    big = make_buffer(kind="uniform", capacity=1_000_000, batch_size=2)
    assert isinstance(big.storage, LazyMemmapStorage)
    small_memmap = make_buffer(kind="uniform", capacity=10, batch_size=2, storage="memmap")
    assert isinstance(small_memmap.storage, LazyMemmapStorage)
    small_memmap.extend(transitions(4))
    assert small_memmap.sample()["observation"].dtype == torch.uint8


def test_bad_buffer_arguments_are_clear_errors():
    with pytest.raises(ValueError, match="'fifo'"):
        make_buffer(kind="fifo", capacity=10, batch_size=2)
    with pytest.raises(ValueError, match="'disk'"):
        make_buffer(capacity=10, batch_size=2, storage="disk")
    with pytest.raises(ValueError, match="alpha=2"):
        make_buffer(capacity=10, batch_size=2, alpha=2)


def test_buffer_state_dict_round_trips_contents_and_priorities():
    buffer = make_buffer(
        kind="prioritized",
        capacity=20,
        batch_size=8,
        alpha=1.0,
        generator=torch.Generator().manual_seed(1),
    )
    buffer.extend(transitions(12))
    buffer.update_priority(torch.arange(12), torch.linspace(0.1, 5.0, 12))
    copy = make_buffer(
        kind="prioritized",
        capacity=20,
        batch_size=8,
        alpha=1.0,
        generator=torch.Generator().manual_seed(1),
    )
    copy.load_state_dict(buffer.state_dict())
    assert len(copy) == 12
    torch.testing.assert_close(copy.storage[:12]["value"], buffer.storage[:12]["value"])
    assert torch.equal(copy.sample()["value"], buffer.sample()["value"])
