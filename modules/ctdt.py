"""CTDT (thesis ch. 4): the joint team network and its decentralized test phase (section 4.4.2).

Training uses a :class:`~phalanx.modules.qnet.MultiAgentQNet` with ``centralized=True``: the
team's views ``(*B, n_agents, C, H, W)`` stacked as channels, the features (which carry the last
action ``a_{t-1}`` and the agent id in BattleEnv) concatenated, every agent's Q-values out. The
previous frame ``o_{t-1}`` enters as extra planes when the env emits a two-frame history (a
``CatFrames`` transform, see :func:`phalanx.collectors.history_transform`).

Test phase: :func:`decentralize` copies the network, replaces its last layer by a fresh
``n_actions`` head and freezes the rest. Each agent ``i`` then feeds only its own view and
features, placed in its own slot ``i mod n_trained`` of the joint input (zeros elsewhere, so the
slot carries the id), and gets its own Q-values. :class:`HeadFineTuner` trains that head.
"""

from __future__ import annotations

import copy

import torch
from phalanx.modules.qnet import DuelingHead, MultiAgentQNet, QNet, as_planes, make_head
from torch import nn


class DecentralizedQNet(nn.Module):
    """One agent's copy of a joint network: ``(*B, n, C, H, W)``, ``(*B, n, F)`` ->
    ``(*B, n, n_actions)``, any ``n`` (agent ``i`` takes slot ``i mod n_trained``).

    Args:
        joint: the trained centralized :class:`MultiAgentQNet` (left untouched).
        n_actions: outputs of the fresh head (defaults to the joint net's actions per agent).

    Cost: each agent runs the joint body on an input of ``n_trained * C`` planes.
    """

    def __init__(self, *, joint: MultiAgentQNet, n_actions: int | None = None) -> None:
        super().__init__()
        if not joint.centralized:
            raise ValueError(
                "decentralize() needs a centralized (joint) network, got centralized=False."
            )
        net: QNet = copy.deepcopy(joint.get_stateful_net(copy=True))
        for parameter in net.parameters():
            parameter.requires_grad_(False)
        in_features = _head_in_features(net.head)
        net.head = make_head(
            in_features=in_features,
            n_actions=n_actions or joint.n_actions,
            dueling=isinstance(net.head, DuelingHead),
        ).to(next(net.body.parameters()).device)
        self.net = net
        self.n_trained = joint.n_agents
        self.view_shape = joint.view_shape

    def forward(self, observation: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        observation = as_planes(observation, features, self.view_shape)
        n_agents = observation.shape[-4]
        slot = torch.arange(n_agents, device=observation.device) % self.n_trained
        one_hot = nn.functional.one_hot(slot, self.n_trained).to(features.dtype)
        view = observation.to(features.dtype).unsqueeze(-4) * one_hot[:, :, None, None, None]
        own_features = features.unsqueeze(-2) * one_hot[:, :, None]
        return self.net(view.flatten(-4, -3), own_features.flatten(-2))


def _head_in_features(head: nn.Module) -> int:
    return head.value.in_features if isinstance(head, DuelingHead) else head.in_features


def decentralize(net: MultiAgentQNet, *, n_actions: int | None = None) -> DecentralizedQNet:
    """Copy a joint CTDT network for the decentralized test phase (fresh head, frozen body)."""
    return DecentralizedQNet(joint=net, n_actions=n_actions)


class HeadFineTuner:
    """Fine-tunes a :class:`DecentralizedQNet`'s head on each agent's own view and id.

    The thesis does not name the head's training target; we distil the centralized network:
    the head regresses, from the agent's own view, the Q-values the joint network gives that
    agent from the whole team's views (mean squared error over active agents), with Adam.

    Args:
        student: the decentralized copy (only its head is trained).
        teacher: the trained joint network.
        lr: Adam learning rate.
    """

    def __init__(
        self, *, student: DecentralizedQNet, teacher: MultiAgentQNet, lr: float = 1e-3
    ) -> None:
        self.student = student
        self.teacher = teacher
        self.optimizer = torch.optim.Adam(student.net.head.parameters(), lr=lr)

    def step(
        self,
        observation: torch.Tensor,
        features: torch.Tensor,
        active: torch.Tensor | None = None,
    ) -> float:
        """One Adam step on ``(*B, n_trained, C, H, W)``, ``(*B, n_trained, F)``; ``active``
        ``(*B, n_trained)`` bool leaves dead or committed agents out. Returns the loss."""
        with torch.no_grad():
            target = self.teacher(observation, features)
        error = (self.student(observation, features) - target).pow(2).mean(-1)
        if active is not None:
            error = error[active]
        loss = error.mean()
        self.optimizer.zero_grad()
        loss.backward()
        self.optimizer.step()
        return float(loss.detach())
