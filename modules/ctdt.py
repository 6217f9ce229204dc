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
from collections.abc import Iterable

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
        return self.net.head(self.features_of(observation, features))

    def features_of(self, observation: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        """The frozen body's output per agent, ``(*B, n, hidden)``: the head's input."""
        observation = as_planes(observation, features, self.view_shape)
        n_agents = observation.shape[-4]
        slot = torch.arange(n_agents, device=observation.device) % self.n_trained
        one_hot = nn.functional.one_hot(slot, self.n_trained).to(features.dtype)
        view = observation.to(features.dtype).unsqueeze(-4) * one_hot[:, :, None, None, None]
        own_features = features.unsqueeze(-2) * one_hot[:, :, None]
        return self.net.features_of(view.flatten(-4, -3), own_features.flatten(-2))


def _head_in_features(head: nn.Module) -> int:
    return head.value.in_features if isinstance(head, DuelingHead) else head.in_features


def decentralize(net: MultiAgentQNet, *, n_actions: int | None = None) -> DecentralizedQNet:
    """Copy a joint CTDT network for the decentralized test phase (fresh head, frozen body)."""
    return DecentralizedQNet(joint=net, n_actions=n_actions)


class HeadFineTuner:
    """Fine-tunes a :class:`DecentralizedQNet`'s head on each agent's own view and id.

    The thesis does not name the head's training target; we distil the centralized network:
    the head regresses, from the agent's own view, the Q-values the joint network gives that
    agent from the whole team's views (mean squared error over active agents). The head is
    linear in its parameters and the body frozen, so :meth:`solve` finds the least-squares head
    in closed form; :meth:`step` is one Adam step on the same error.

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

    @torch.no_grad()
    def solve(self, batches: Iterable[tuple[torch.Tensor, ...]], *, ridge: float = 1e-4) -> float:
        """Set the head to the least-squares fit over ``batches`` of ``(observation, features,
        active)`` (as :meth:`step` reads them), a ridge of ``ridge`` times the mean diagonal of
        the normal equations keeping it well posed. A dueling head gets the same function
        (``V`` the actions' mean, ``A`` the rest). Returns the fit's mean squared error."""
        gram = cross = None
        rows, total = 0, 0.0
        for observation, features, active in batches:
            hidden = self.student.features_of(observation, features)[active].double()
            target = self.teacher(observation, features)[active].double()
            inputs = torch.cat([hidden, torch.ones_like(hidden[:, :1])], -1)
            gram = inputs.T @ inputs if gram is None else gram + inputs.T @ inputs
            cross = inputs.T @ target if cross is None else cross + inputs.T @ target
            total, rows = total + float(target.pow(2).sum()), rows + target.shape[0]
        if gram is None or rows == 0:
            raise ValueError("the head's least-squares fit needs at least one active agent.")
        eye = torch.eye(gram.shape[0], dtype=gram.dtype, device=gram.device)
        damped = gram + ridge * gram.diagonal().mean() * eye
        solution = torch.linalg.solve(damped, cross)  # (hidden + 1, n_actions)
        _set_head(self.student.net.head, solution[:-1], solution[-1])
        fitted = float((solution * (gram @ solution)).sum() - 2 * (solution * cross).sum())
        return (total + fitted) / (rows * solution.shape[1])


def _set_head(head: nn.Module, kernel: torch.Tensor, bias: torch.Tensor) -> None:
    """Give ``head`` (a linear layer or a :class:`DuelingHead`) the function
    ``hidden @ kernel + bias``."""
    if isinstance(head, DuelingHead):
        head.value.kernel.copy_(kernel.mean(-1, keepdim=True))
        head.value.bias.copy_(bias.mean(-1, keepdim=True))
        head.advantage.kernel.copy_(kernel - kernel.mean(-1, keepdim=True))
        head.advantage.bias.copy_(bias - bias.mean(-1, keepdim=True))
    else:
        head.kernel.copy_(kernel)
        head.bias.copy_(bias)
