"""The centralized baseline's network (thesis ch. 5): one joint net for a team of any size.

:class:`TiledJointQNet` is the ``joint`` :class:`~phalanx.modules.qnet.MultiAgentQNet` (the
team's ``n`` views stacked as channels, every agent's Q-values out) that also acts for a team of
another size ``N`` (zero-shot evaluation): the agents, in index order, are cut into
``ceil(N / n)`` chunks of ``n`` and the one central net computes each chunk's actions, as if each
chunk had its own lead agent. The last chunk (and a team smaller than ``n``) is filled by
wrapping around to the first agents (agent ``j`` of the padded list is agent ``j mod N``); the
outputs of those repeated slots are dropped. With exactly ``n`` agents it is the plain joint net.

:class:`PooledTeamQNet` is the other option (``algo.network=pooled``): per-agent encoders of the
aligned views, pooled over the team before the joint head; it serves any team size as one.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from phalanx.modules.linear import Linear
from phalanx.modules.qnet import MultiAgentQNet, QNet, as_planes, make_head
from torch import nn


class TiledJointQNet(MultiAgentQNet):
    """Joint Q-network of a team: ``(*B, N, C, H, W)`` uint8 + ``(*B, N, F)`` ->
    ``(*B, N, n_actions)`` for any ``N`` (chunks of ``n_agents``, see the module docstring).

    Takes :class:`~phalanx.modules.qnet.MultiAgentQNet`'s arguments except ``share_params`` and
    ``centralized`` (always one joint network) and ``identical_init``/``extra_agents`` (per-agent
    nets only).
    """

    def __init__(self, **kwargs) -> None:
        fixed = {"share_params", "centralized", "identical_init", "extra_agents"} & set(kwargs)
        if fixed:
            raise ValueError(f"TiledJointQNet fixes {sorted(fixed)}; do not pass them.")
        super().__init__(share_params=True, centralized=True, **kwargs)

    def _forward_joint(self, view: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        n_agents = view.shape[-4]
        if n_agents == self.n_agents:
            return super()._forward_joint(view, features)
        chunks = -(-n_agents // self.n_agents)
        index = torch.arange(chunks * self.n_agents, device=view.device) % n_agents
        agent_dim = view.ndim - 4
        tiled_view = view.index_select(agent_dim, index).unflatten(
            agent_dim, (chunks, self.n_agents)
        )
        tiled_features = features.index_select(agent_dim, index).unflatten(
            agent_dim, (chunks, self.n_agents)
        )
        q_values = super()._forward_joint(tiled_view, tiled_features)
        return q_values.flatten(agent_dim, agent_dim + 1)[..., :n_agents, :]


class PooledTeamQNet(nn.Module):
    """One central network for a team, over the agents' aligned views: ``(*B, N, C, H, W)``
    uint8 + ``(*B, N, F)`` -> ``(*B, N, n_actions)`` for any ``N``.

    A shared encoder embeds each agent's own view (centred on it) and features, ``h_j``; every
    agent's Q-values come from one head over ``(h_i, mean_j h_j)``. Each agent's action depends
    on the whole team's observation, so it is a centralized network, but its size does not grow
    with the team and a team of any size is served as one (no index chunks).

    Args:
        n_agents: the trained team size, if any (kept for the learners; the network ignores it).
        in_channels, view_size, n_features, n_actions: one agent's view planes, view side,
            feature length and action count.
        trunk, hidden_sizes, channels, dueling: the encoder's trunk and body and the head (see
            :class:`~phalanx.modules.qnet.QNet`).
        device: where the parameters live.
    """

    share_params = True
    centralized = True

    def __init__(
        self,
        *,
        in_channels: int,
        view_size: int,
        n_features: int,
        n_actions: int,
        n_agents: int | None = None,
        trunk: str = "cnn",
        hidden_sizes: Sequence[int] = (256, 256),
        channels: Sequence[int] = (32, 32),
        dueling: bool = False,
        device: torch.device | str | None = None,
    ) -> None:
        super().__init__()
        self.n_agents, self.n_actions = n_agents, n_actions
        self.view_shape = (in_channels, view_size, view_size)
        width = hidden_sizes[-1]
        self.encoder = QNet(
            in_channels=in_channels,
            view_size=view_size,
            n_features=n_features,
            n_actions=1,
            trunk=trunk,
            hidden_sizes=hidden_sizes,
            channels=channels,
            device=device,
        )
        self.head = nn.Sequential(
            Linear(2 * width, width),
            nn.ReLU(),
            make_head(in_features=width, n_actions=n_actions, dueling=dueling),
        )
        if device is not None:
            self.head.to(device)

    def forward(self, observation: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        view = as_planes(observation, features, self.view_shape).to(features.dtype)
        embedded = self.encoder.features_of(view, features)
        team = embedded.mean(-2, keepdim=True).expand_as(embedded)
        return self.head(torch.cat([embedded, team], -1))
