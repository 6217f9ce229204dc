"""Loss modules: torchrl's ``DQNLoss`` and ``DDPGLoss`` keyed for a group's agent or team
transitions, and the MAPF-DQN target network (the agents' mean). The algorithms that train with
them are in :mod:`phalanx.algorithms`."""

from phalanx.losses.dqn import agent_value_network, make_dqn_loss
from phalanx.losses.maddpg import make_maddpg_loss
from phalanx.losses.targets import AgentMeanHardUpdate, agent_mean

__all__ = [
    "AgentMeanHardUpdate",
    "agent_mean",
    "agent_value_network",
    "make_dqn_loss",
    "make_maddpg_loss",
]
