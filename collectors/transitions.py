"""Turn a collector batch (groups nested, ``[B, T]`` or ``[B*T]``) into replay transitions.

Agent ``i`` is active at step t when it is alive (``alive`` flag) or not yet committed
(``committed`` flag); groups without a flag are always active. An agent that becomes inactive
at ``t+1`` (it committed or died) ends its own episode there, so its transition is terminal.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase

FLAG_KEYS = ("alive", "committed")


def active_agents(group_td: TensorDictBase) -> torch.Tensor:
    """``[*, n]`` bool: agents that still act (alive, or not committed)."""
    if "alive" in group_td:
        return group_td.get("alive").bool()
    if "committed" in group_td:
        return ~group_td.get("committed").bool()
    return torch.ones(group_td.batch_size, dtype=torch.bool, device=group_td.device)


def _agent_end(next_group: TensorDictBase, key: str, next_active: torch.Tensor) -> torch.Tensor:
    ended = next_group.get(key).reshape(next_active.shape).bool()
    return (ended | ~next_active).unsqueeze(-1)


def team_transitions(batch: TensorDictBase, group: str) -> TensorDict:
    """Team transitions ``[M]`` (joint/CTDT mode) from a collector batch.

    Returns a TensorDict with ``(group, "observation")`` ``[M, n, C, S, S]``,
    ``(group, "features")`` ``[M, n, F]``, ``(group, "action")`` ``[M, n]``,
    ``(group, "mask")`` ``[M, n]`` (agent active at t) and ``("next", group, key)`` for
    ``observation``, ``features``, ``reward`` ``[M, n, 1]``, ``done`` and ``terminated``
    ``[M, n, 1]`` (per agent: the episode ended or the agent became inactive). Steps where no
    agent of the group is active are dropped.
    """
    flat = batch.reshape(-1)
    current, following = flat.get(group), flat.get(("next", group))
    mask, next_active = active_agents(current), active_agents(following)
    out = TensorDict(
        {
            group: {
                "observation": current.get("observation"),
                "features": current.get("features"),
                "action": current.get("action"),
                "mask": mask,
            },
            "next": {
                group: {
                    "observation": following.get("observation"),
                    "features": following.get("features"),
                    "reward": following.get("reward"),
                    "done": _agent_end(following, "done", next_active),
                    "terminated": _agent_end(following, "terminated", next_active),
                }
            },
        },
        batch_size=flat.batch_size,
        device=flat.device,
    )
    return out[mask.any(-1)]


def agent_transitions(batch: TensorDictBase, group: str) -> TensorDict:
    """Agent transitions ``[N]``, one per agent-step where the agent was active at t.

    Keys: ``observation`` ``[N, C, S, S]``, ``features`` ``[N, F]``, ``action`` ``[N]``,
    ``agent_index`` ``[N]``, ``("next", key)`` for ``observation``, ``features``, ``reward``
    ``[N, 1]``, ``done`` and ``terminated`` ``[N, 1]``.
    """
    team = team_transitions(batch, group)
    mask = team.get((group, "mask"))
    n_agents = mask.shape[-1]
    agent_index = torch.arange(n_agents, device=mask.device).expand_as(mask)
    per_agent = team.get(group).exclude("mask")
    per_agent.set("agent_index", agent_index)
    per_agent.set("next", team.get(("next", group)))
    return per_agent[mask]
