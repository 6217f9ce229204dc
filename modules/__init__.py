"""Q-networks (MLP/CNN trunks, dueling head), shared / per-agent / joint team nets, CTDT's
decentralized test phase, the centralized baseline's tiled joint net, MADDPG's Gumbel-softmax
actors and central critic, and the torchrl actor wrapper. The bots (``greedy``, ``scripted``)
live in their own modules and are imported where used."""

from phalanx.modules.actor import group_action_spec, make_q_actor
from phalanx.modules.centralized import PooledTeamQNet, TiledJointQNet
from phalanx.modules.ctdt import DecentralizedQNet, HeadFineTuner, decentralize
from phalanx.modules.maddpg import (
    CentralCritic,
    GumbelSoftmaxActor,
    PooledCritic,
    PooledHeadsCritic,
    make_gumbel_policy,
    straight_through_gumbel,
)
from phalanx.modules.qnet import AgentMeanNet, DuelingHead, GRUCell, MultiAgentQNet, QNet, make_head
from phalanx.modules.random_policy import RandomGroupPolicy
from phalanx.modules.recurrent import StatefulMultiAgentQNet, StatefulQModule, StatefulQNet

__all__ = [
    "AgentMeanNet",
    "CentralCritic",
    "DecentralizedQNet",
    "DuelingHead",
    "GRUCell",
    "GumbelSoftmaxActor",
    "HeadFineTuner",
    "MultiAgentQNet",
    "PooledCritic",
    "PooledHeadsCritic",
    "PooledTeamQNet",
    "QNet",
    "RandomGroupPolicy",
    "StatefulMultiAgentQNet",
    "StatefulQModule",
    "StatefulQNet",
    "TiledJointQNet",
    "decentralize",
    "group_action_spec",
    "make_gumbel_policy",
    "make_head",
    "make_q_actor",
    "straight_through_gumbel",
]
