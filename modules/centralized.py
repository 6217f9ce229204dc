"""The centralized baseline's network (thesis ch. 5): one joint net for a team of any size.

:class:`TiledJointQNet` is the ``joint`` :class:`~phalanx.modules.qnet.MultiAgentQNet` (the
team's ``n`` views stacked as channels, every agent's Q-values out) that also acts for a team of
another size ``N`` (zero-shot evaluation): the agents, in index order, are cut into
``ceil(N / n)`` chunks of ``n`` and the one central net computes each chunk's actions, as if each
chunk had its own lead agent. The last chunk (and a team smaller than ``n``) is filled by
wrapping around to the first agents (agent ``j`` of the padded list is agent ``j mod N``); the
outputs of those repeated slots are dropped. With exactly ``n`` agents it is the plain joint net.
"""

from __future__ import annotations

import torch
from phalanx.modules.qnet import MultiAgentQNet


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
