"""Exploration and annealing schedules: a value as a function of the frames seen.

Schedules are stateless (the value depends only on the frame count the caller passes), so an
exact resume needs only the learner's frame counter.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field


class PiecewiseLinearSchedule:
    """Linear interpolation between breakpoints ``(frames[j], values[j])`` (thesis figure 3.4:
    epsilon from 1 to 0.01 over several linear pieces); constant outside the first and last.

    Args:
        frames: increasing frame counts of the breakpoints.
        values: the schedule's value at each breakpoint.
    """

    def __init__(self, *, frames: Sequence[float], values: Sequence[float]) -> None:
        if len(frames) != len(values) or len(frames) < 1:
            raise ValueError(
                f"frames and values must have the same positive length, got {list(frames)} and "
                f"{list(values)}."
            )
        if any(b < a for a, b in zip(frames, frames[1:], strict=False)):
            raise ValueError(f"frames must be non-decreasing, got {list(frames)}.")
        self.frames = [float(x) for x in frames]
        self.values = [float(v) for v in values]

    def __call__(self, frames_seen: float) -> float:
        if frames_seen <= self.frames[0]:
            return self.values[0]
        for (x0, v0), (x1, v1) in zip(
            zip(self.frames, self.values, strict=True),
            zip(self.frames[1:], self.values[1:], strict=True),
            strict=False,
        ):
            if frames_seen <= x1:
                weight = (frames_seen - x0) / (x1 - x0) if x1 > x0 else 1.0
                return v0 + weight * (v1 - v0)
        return self.values[-1]


class LinearSchedule(PiecewiseLinearSchedule):
    """From ``start`` to ``end`` linearly over ``frames`` frames, then constant (thesis ch. 5:
    epsilon 0.5 -> 0.01 over the first half of training)."""

    def __init__(self, *, start: float, end: float, frames: float) -> None:
        if frames <= 0:
            raise ValueError(f"frames must be positive, got {frames}.")
        super().__init__(frames=[0.0, frames], values=[start, end])


SCHEDULE_KINDS = ("piecewise", "linear", "constant")


@dataclass
class ExplorationConfig:
    """Epsilon-greedy exploration: epsilon as a function of env frames (figure 3.4)."""

    kind: str = "piecewise"
    """``piecewise`` (breakpoints below), ``linear`` (first to last value) or ``constant``."""
    anneal_frames: int = 1_000_000
    """Env frames (collector frames, not agent steps) over which epsilon reaches its last value."""
    fractions: list[float] = field(default_factory=lambda: [0.0, 0.1, 0.3, 0.6, 1.0])
    """Breakpoints as fractions of ``anneal_frames`` (``piecewise``)."""
    values: list[float] = field(default_factory=lambda: [1.0, 0.5, 0.2, 0.05, 0.01])
    """Epsilon at each breakpoint; ``linear`` uses the first and last, ``constant`` the first."""
    eval_epsilon: float = 0.0
    """Epsilon of the deterministic evaluation policy (0 = greedy)."""

    def build(self) -> PiecewiseLinearSchedule:
        """The schedule ``frames_seen -> epsilon``."""
        if self.kind not in SCHEDULE_KINDS:
            raise ValueError(
                f"exploration kind must be one of {SCHEDULE_KINDS}, got {self.kind!r}."
            )
        if self.kind == "constant":
            return PiecewiseLinearSchedule(frames=[0.0], values=[self.values[0]])
        if self.kind == "linear":
            return LinearSchedule(
                start=self.values[0], end=self.values[-1], frames=self.anneal_frames
            )
        return PiecewiseLinearSchedule(
            frames=[f * self.anneal_frames for f in self.fractions], values=self.values
        )
