"""Replay memories: torchrl's prioritized (proportional, thesis eqs. 4.1-4.3) or uniform buffer."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from phalanx.collectors.schedules import LinearSchedule
from torchrl.data import (
    LazyMemmapStorage,
    LazyTensorStorage,
    TensorDictPrioritizedReplayBuffer,
    TensorDictReplayBuffer,
)
from torchrl.data.replay_buffers import RandomSampler

BUFFER_KINDS = ("prioritized", "uniform")
STORAGE_KINDS = ("auto", "tensor", "memmap")
#: ``storage="auto"`` switches to a memory-mapped file above this many transitions.
MEMMAP_ABOVE = 200_000


@dataclass
class BufferConfig:
    """The replay memory of one team (one per group)."""

    kind: str = "prioritized"
    """``prioritized`` (proportional prioritization, importance weights) or ``uniform``."""
    capacity: int = 1_000_000
    """Transitions kept (thesis ch. 5: 1e6); agent transitions or team transitions by mode."""
    batch_size: int = 128
    """Transitions per minibatch (per agent in MAPF-DQN)."""
    alpha: float = 0.6
    """Prioritization exponent lambda of eq. 4.2 (0 = uniform)."""
    beta: float = 0.4
    """Initial importance-sampling exponent, annealed linearly to 1 over ``beta_frames``."""
    beta_frames: int = 1_000_000
    """Env frames over which beta reaches 1."""
    eps: float = 1e-6
    """mu of eq. 4.2: added to |TD error| so no priority is zero."""
    storage: str = "auto"
    """``tensor`` (RAM), ``memmap`` (a file) or ``auto`` (memmap above 200,000 transitions)."""

    def beta_schedule(self) -> LinearSchedule:
        """``frames_seen -> beta``, from ``beta`` to 1."""
        return LinearSchedule(start=self.beta, end=1.0, frames=max(self.beta_frames, 1))

    def build(
        self,
        *,
        device: torch.device | str = "cpu",
        generator: torch.Generator | None = None,
        batch_size: int | None = None,
    ) -> TensorDictReplayBuffer:
        """The buffer; ``batch_size`` overrides the config's (MAPF-DQN samples one minibatch
        per agent at once)."""
        return make_buffer(
            kind=self.kind,
            capacity=self.capacity,
            batch_size=batch_size or self.batch_size,
            alpha=self.alpha,
            beta=self.beta,
            eps=self.eps,
            storage=self.storage,
            device=device,
            generator=generator,
        )


def make_buffer(
    *,
    kind: str = "prioritized",
    capacity: int,
    batch_size: int,
    alpha: float = 0.6,
    beta: float = 0.4,
    eps: float = 1e-6,
    storage: str = "auto",
    device: torch.device | str = "cpu",
    generator: torch.Generator | None = None,
) -> TensorDictReplayBuffer:
    """A torchrl replay buffer of TensorDicts (dtypes kept: uint8 views stay uint8).

    ``prioritized``: :class:`~torchrl.data.TensorDictPrioritizedReplayBuffer`, priority
    ``(|delta| + eps) ** alpha`` (eq. 4.2), sampled proportionally (eq. 4.3); samples carry
    ``"index"`` and ``"priority_weight"`` (importance weights ``(N P(j)) ** -beta``, normalized by
    the largest). Set ``buffer.sampler.beta`` to anneal beta. ``uniform``:
    :class:`~torchrl.data.TensorDictReplayBuffer` with a random sampler.
    """
    if kind not in BUFFER_KINDS:
        raise ValueError(f"buffer kind must be one of {BUFFER_KINDS}, got {kind!r}.")
    if storage not in STORAGE_KINDS:
        raise ValueError(f"buffer storage must be one of {STORAGE_KINDS}, got {storage!r}.")
    if capacity < 1 or batch_size < 1:
        raise ValueError(
            f"capacity and batch_size must be positive, got capacity={capacity}, "
            f"batch_size={batch_size}."
        )
    use_memmap = storage == "memmap" or (storage == "auto" and capacity > MEMMAP_ABOVE)
    storage_class = LazyMemmapStorage if use_memmap else LazyTensorStorage
    backing = storage_class(capacity, device=device)
    if kind == "prioritized":
        if not 0.0 <= alpha <= 1.0 or beta < 0.0 or eps <= 0.0:
            raise ValueError(
                f"need 0 <= alpha <= 1, beta >= 0, eps > 0; got alpha={alpha}, beta={beta}, "
                f"eps={eps}."
            )
        return TensorDictPrioritizedReplayBuffer(
            alpha=alpha,
            beta=beta,
            eps=eps,
            storage=backing,
            batch_size=batch_size,
            generator=generator,
        )
    return TensorDictReplayBuffer(
        storage=backing, sampler=RandomSampler(), batch_size=batch_size, generator=generator
    )
