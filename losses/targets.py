"""The MAPF-DQN target network: the mean of the agents' weights (thesis eq. 5.1)."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.objectives import HardUpdate


class AgentMeanHardUpdate(HardUpdate):
    """Hard target update with the mean of the agents' parameters (MAPF-DQN, eq. 5.1).

    Every ``value_network_update_interval + 1`` steps (torchrl's HardUpdate counting) each
    target leaf ``[n_agents, ...]`` is set to the agent-mean of its source, expanded over the
    agent dim, so every agent bootstraps from the same averaged network ``theta^-``. With
    ``consensus = c > 0`` each agent's own network then moves the share ``c`` of the way to
    that mean, ``theta^i <- theta^i + c (theta^- - theta^i)`` (0: the thesis's independent
    networks; 1: every agent on the mean after each update).
    """

    def __init__(self, loss_module, *, value_network_update_interval, consensus: float = 0.0):
        super().__init__(loss_module, value_network_update_interval=value_network_update_interval)
        if not 0.0 <= consensus <= 1.0:
            raise ValueError(f"consensus must be in [0, 1], got {consensus!r}.")
        self.consensus = float(consensus)

    def _step(self, p_source, p_target) -> None:
        if self.counter == self.value_network_update_interval:
            p_target.data.copy_(agent_mean(p_source.data))
            if self.consensus:
                p_source.data.lerp_(p_target.data, self.consensus)

    def refresh(self) -> None:
        """Set the target to the agents' mean now."""
        for key, source in self._sources.items():
            self._targets.get(f"target_{key}").data.copy_(agent_mean(source.data))


def agent_mean(params):
    """Each leaf ``[n_agents, ...]`` replaced by its mean over the agents, expanded back."""

    def mean(tensor: torch.Tensor) -> torch.Tensor:
        return tensor.mean(0, keepdim=True).expand_as(tensor).clone()

    return params.apply(mean) if isinstance(params, TensorDictBase) else mean(params)
