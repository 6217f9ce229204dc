"""Algorithms (Hydra group ``algo``): one ``@dataclass`` config and its learner per method,
registered by name in :data:`ALGOS` with :func:`register`.

Every module of this package is imported with it, so adding an algorithm is one module here,
one ``configs/algo/<name>.yaml`` and its test (``docs/adding-an-algorithm.md``).
"""

import importlib
import pkgutil

from phalanx.algorithms.base import (
    ALGOS,
    Algorithm,
    AlgorithmConfig,
    FixedPolicyLearner,
    GroupLearner,
    group_dims,
    register,
    supports_q_learning,
)
from phalanx.algorithms.bots import GreedyConfig, RandomConfig, ScriptedConfig
from phalanx.algorithms.centralized import CentralizedConfig
from phalanx.algorithms.ctdt import CTDTConfig, decentralized_actor
from phalanx.algorithms.dqn import (
    DDQNConfig,
    DQNConfig,
    DuelingDDQNConfig,
    DuelingDQNConfig,
    QLearner,
    TeamQLearner,
)
from phalanx.algorithms.maddpg import MADDPGConfig, MADDPGLearner, SequenceMADDPGLearner
from phalanx.algorithms.mapf_dqn import MAPFDQNConfig

__all__ = [
    "ALGOS",
    "Algorithm",
    "AlgorithmConfig",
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
    "SequenceMADDPGLearner",
    "MAPFDQNConfig",
    "QLearner",
    "RandomConfig",
    "ScriptedConfig",
    "TeamQLearner",
    "decentralized_actor",
    "group_dims",
    "register",
    "supports_q_learning",
]

# the modules not named above (a new algorithm's) register themselves on import
for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")
