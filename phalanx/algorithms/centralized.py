"""The centralized baseline (thesis ch. 5, section 5.5.1): "a team's strategy is computed by a
central agent and subsequently communicated to all teammates".

One network per team, the ``joint`` CNN of chapter 3 (:class:`~phalanx.modules.TiledJointQNet`:
the team's views stacked as channels, features concatenated, every agent's Q-values out), trained
like the other chapter-5 learners: double-DQN target (eq. 5.2), Huber loss, Adam, hard target
update every tau steps, team transitions with a per-agent mask in a prioritized memory, and the
chapter-5 values (lr 1e-4, gamma 0.9, batch 128, target every 10,000 steps, epsilon linear
0.5 -> 0.01, memory 1e6). The thesis does not say which memory the baseline used: it has
MAPF-DQN's, so that the two differ only in the network.

Team size: the joint net is built for the training team's ``n`` agents. A team of another size
(zero-shot evaluation on a larger grid) is cut into chunks of ``n`` agents by index, each chunk's
actions computed by the same central net (the last chunk filled by wrapping around to the first
agents); see :mod:`phalanx.modules.centralized`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import torch
from torchrl.envs import EnvBase

from phalanx.algorithms.base import group_dims, register
from phalanx.algorithms.dqn import DQNConfig, TeamQLearner
from phalanx.collectors.buffer import BufferConfig
from phalanx.collectors.schedules import ExplorationConfig
from phalanx.modules.centralized import PooledTeamQNet, TiledJointQNet

#: values of ``algo.network``.
NETWORKS = ("joint", "pooled")


@register
@dataclass
class CentralizedConfig(DQNConfig):
    """Centralized baseline (ch. 5): one joint CNN per team computes every teammate's action;
    double DQN. Teams larger or smaller than trained are served in chunks of the trained size."""

    name: ClassVar[str] = "centralized"
    MODES: ClassVar[tuple[str, ...]] = ("joint",)

    mode: str = "joint"
    trunk: str = "cnn"
    double_dqn: bool = True
    gamma: float = 0.9
    buffer: BufferConfig = field(default_factory=lambda: BufferConfig(kind="prioritized"))
    exploration: ExplorationConfig = field(
        default_factory=lambda: ExplorationConfig(kind="linear", values=[0.5, 0.01])
    )
    network: str = "joint"
    """``joint``: the team's views stacked as channels (the thesis's input; other team sizes in
    index chunks of the trained size); ``pooled``: each agent's aligned view encoded, pooled
    over the team before the joint head (:class:`~phalanx.modules.PooledTeamQNet`; any team
    size as one)."""

    def _check(self) -> None:
        super()._check()
        if self.network not in NETWORKS:
            raise ValueError(
                f"centralized network must be one of {NETWORKS}, got {self.network!r}."
            )

    def build(
        self, *, env: EnvBase, group: str, device: torch.device | str = "cpu", seed: int = 0
    ) -> TeamQLearner:
        """The learner of ``group`` (its joint net initialised from ``seed``)."""
        self._check()
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            net_class = TiledJointQNet if self.network == "joint" else PooledTeamQNet
            net = net_class(
                **group_dims(env, group),
                trunk=self.trunk,
                hidden_sizes=self.hidden_sizes,
                channels=self.channels,
                dueling=self.dueling,
                device=device,
            )
        return TeamQLearner(config=self, env=env, group=group, net=net, seed=seed, device=device)
