"""The DQN family, CTDT and MAPF-DQN as :class:`GroupLearner` s, and the ``ALGOS`` registry."""

from phalanx.losses.algos import (
    ALGOS,
    CTDTConfig,
    DDQNConfig,
    DQNConfig,
    DuelingDDQNConfig,
    DuelingDQNConfig,
    GreedyConfig,
    MAPFDQNConfig,
    RandomConfig,
    ScriptedConfig,
    group_dims,
)
from phalanx.losses.ctdt import decentralized_actor
from phalanx.losses.learner import AgentMeanHardUpdate, FixedPolicyLearner, GroupLearner, QLearner

__all__ = [
    "ALGOS",
    "AgentMeanHardUpdate",
    "CTDTConfig",
    "DDQNConfig",
    "DQNConfig",
    "DuelingDDQNConfig",
    "DuelingDQNConfig",
    "FixedPolicyLearner",
    "GreedyConfig",
    "GroupLearner",
    "MAPFDQNConfig",
    "QLearner",
    "RandomConfig",
    "ScriptedConfig",
    "decentralized_actor",
    "group_dims",
]
