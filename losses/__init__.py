"""The DQN family, CTDT, MAPF-DQN and the chapter-5 baselines (centralized, discrete MADDPG) as
:class:`GroupLearner` s, and the ``ALGOS`` registry."""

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
from phalanx.losses.centralized import CentralizedConfig
from phalanx.losses.ctdt import decentralized_actor
from phalanx.losses.learner import AgentMeanHardUpdate, FixedPolicyLearner, GroupLearner, QLearner
from phalanx.losses.maddpg import MADDPGConfig, MADDPGLearner

# the baselines import the DQN configs from ``algos``, so they join its registry here
ALGOS.update({config.name: config for config in (CentralizedConfig, MADDPGConfig)})

__all__ = [
    "ALGOS",
    "AgentMeanHardUpdate",
    "CTDTConfig",
    "CentralizedConfig",
    "DDQNConfig",
    "DQNConfig",
    "DuelingDDQNConfig",
    "DuelingDQNConfig",
    "FixedPolicyLearner",
    "GreedyConfig",
    "GroupLearner",
    "MADDPGConfig",
    "MADDPGLearner",
    "MAPFDQNConfig",
    "QLearner",
    "RandomConfig",
    "ScriptedConfig",
    "decentralized_actor",
    "group_dims",
]
