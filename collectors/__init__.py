"""Collectors, replay memories, exploration schedules and transition flattening."""

from phalanx.collectors.buffer import BufferConfig, make_buffer
from phalanx.collectors.collector import history_transform, make_collector
from phalanx.collectors.schedules import ExplorationConfig, LinearSchedule, PiecewiseLinearSchedule
from phalanx.collectors.transitions import (
    active_agents,
    agent_sequences,
    agent_transitions,
    team_sequences,
    team_transitions,
)

__all__ = [
    "BufferConfig",
    "ExplorationConfig",
    "LinearSchedule",
    "PiecewiseLinearSchedule",
    "active_agents",
    "agent_sequences",
    "agent_transitions",
    "history_transform",
    "make_buffer",
    "make_collector",
    "team_sequences",
    "team_transitions",
]
