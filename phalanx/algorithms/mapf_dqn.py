"""MAPF-DQN (thesis chapter 5): one network per agent (stacked parameters, vmapped), one central
prioritized memory of the team's agent transitions, each agent training on its own minibatch,
target = the mean of the agents' weights (eq. 5.1) every tau steps, double target (eq. 5.2);
chapter 5's values (lr 1e-4, gamma 0.9, batch 128, target every 10,000 steps, epsilon linear
0.5 -> 0.01, memory 1e6). With more agents than trained (zero-shot evaluation), agent ``i``
uses network ``i mod n`` or the agents' mean network (``extra_agents``); ``test_network=mean``
evaluates every agent on the mean network."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

from torch import nn

from phalanx.algorithms.base import register
from phalanx.algorithms.dqn import DQNConfig
from phalanx.collectors.buffer import BufferConfig
from phalanx.collectors.schedules import ExplorationConfig
from phalanx.modules.qnet import AgentMeanNet, MultiAgentQNet

#: what MAPF-DQN's agents act with at evaluation: each its own network, or the agents' mean.
TEST_NETWORKS = ("own", "mean")


@register
@dataclass
class MAPFDQNConfig(DQNConfig):
    """MAPF-DQN (module docstring)."""

    name: ClassVar[str] = "mapf_dqn"
    MODES: ClassVar[tuple[str, ...]] = ("per_agent",)

    mode: str = "per_agent"
    double_dqn: bool = True
    gamma: float = 0.9
    buffer: BufferConfig = field(default_factory=lambda: BufferConfig(kind="prioritized"))
    exploration: ExplorationConfig = field(
        default_factory=lambda: ExplorationConfig(kind="linear", values=[0.5, 0.01])
    )
    identical_init: bool = True
    """Every agent's network starts from the same weights (theta^i = theta^- at t = 0, as
    Algorithm 2 line 1), so that their mean (eq. 5.1) is a meaningful network."""
    extra_agents: str = "modulo"
    """Teams larger than trained (evaluation): agent ``i`` uses network ``i mod n``
    (``modulo``) or, beyond the trained agents, the agents' mean network (``mean``)."""
    test_network: str = "own"
    """What the agents act with in evaluations: each its own network (``own``, the thesis's
    "each agent of the team has its own main network"; extra agents as ``extra_agents`` says)
    or every agent the mean of the agents' current weights (``mean``: eq. 5.1's averaged
    network, one copy per agent, each on its own view). Training is the same either way."""

    consensus: float = 0.0
    """At every target update, after the target is set to the agents' mean, each agent's
    network moves this share of the way to it (0: independent networks, the thesis; 1: every
    agent restarts from the mean)."""

    def _check(self) -> None:
        super()._check()
        if not 0.0 <= self.consensus <= 1.0:
            raise ValueError(f"mapf_dqn consensus must be in [0, 1], got {self.consensus!r}.")
        if self.test_network not in TEST_NETWORKS:
            raise ValueError(
                f"mapf_dqn test_network must be one of {TEST_NETWORKS}, got {self.test_network!r}."
            )
        if self.test_network == "mean" and self.stateful:
            raise ValueError(
                "mapf_dqn test_network=mean averages feed-forward or view-history nets; it "
                "needs algo.sequence_length=0 with recurrent=true, got "
                f"sequence_length={self.sequence_length}."
            )

    def target_consensus(self) -> float:
        return self.consensus

    def test_net(self, net: MultiAgentQNet) -> nn.Module:
        """Each agent's own network, or the agents' mean network (``test_network``)."""
        return AgentMeanNet(net) if self.test_network == "mean" else net

    def _net_options(self) -> dict[str, Any]:
        """One network per agent, every one from the same weights (``identical_init``)."""
        return {
            "share_params": False,
            "centralized": False,
            "identical_init": self.identical_init,
            "extra_agents": self.extra_agents,
        }
