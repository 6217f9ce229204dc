"""Q-networks (MLP/CNN trunks, dueling head), shared / per-agent / joint team nets, CTDT's
decentralized test phase, and the torchrl actor wrapper. The bots (``greedy``, ``scripted``)
live in their own modules and are imported where used."""

from phalanx.modules.actor import group_action_spec, make_q_actor
from phalanx.modules.ctdt import DecentralizedQNet, HeadFineTuner, decentralize
from phalanx.modules.qnet import DuelingHead, MultiAgentQNet, QNet, make_head
from phalanx.modules.random_policy import RandomGroupPolicy

__all__ = [
    "DecentralizedQNet",
    "DuelingHead",
    "HeadFineTuner",
    "MultiAgentQNet",
    "QNet",
    "RandomGroupPolicy",
    "decentralize",
    "group_action_spec",
    "make_head",
    "make_q_actor",
]
