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


def _step_entries(current: TensorDictBase, following: TensorDictBase) -> dict:
    """A step's stored entries of one group, ``[*, n]``: what the agents saw and did, and
    ``next``'s observation, reward and per-agent ends; plus ``mask`` (active at t)."""
    mask, next_active = active_agents(current), active_agents(following)
    return {
        "observation": current.get("observation"),
        "features": current.get("features"),
        "action": current.get("action"),
        "mask": mask,
        "next": {
            "observation": following.get("observation"),
            "features": following.get("features"),
            "reward": following.get("reward"),
            "done": _agent_end(following, "done", next_active),
            "terminated": _agent_end(following, "terminated", next_active),
        },
    }


def n_step_entries(entries: dict, *, n_step: int, gamma: float, team: bool = False) -> dict:
    """``n``-step returns over the time axis of a ``[B, T]`` batch's step entries
    (:func:`_step_entries`, ``[B, T, n_agents, ...]``).

    Per agent and step ``t``: ``next.reward`` becomes ``sum_k gamma^k r_{t+k}`` over the steps
    ``t .. t + K - 1`` with ``K = min(n_step, steps to the agent's own end (its next.done:
    episode end or commit/death) inclusive, steps left in the batch)``; ``next``'s observation,
    features, done and terminated become those of step ``t + K - 1``; and ``steps_to_next_obs``
    ``[B, T, n_agents, 1]`` holds ``K``, which torchrl's TD(0) estimator reads to discount the
    bootstrap by ``gamma^K``. A window cut by the batch's end bootstraps from where it stops.

    ``team=True`` (team transitions, whose ``next`` is one joint observation): the window
    ``K`` is the team's, cut where every agent has ended or by the batch's end, so all agents'
    ``next`` entries come from the same step; an agent's reward still stops at its own end,
    where its transition is terminal (its ``done`` stays set once it has ended).
    """
    following = dict(entries["next"])
    reward, done = following["reward"], following["done"]
    stop = done.all(2, keepdim=True).expand_as(done) if team else done
    steps = reward.shape[1]
    time = torch.arange(steps, device=reward.device).view(1, steps, 1, 1)
    last = time.expand_as(done).clone()
    total = reward.clone()
    window, earning = ~stop, ~done
    for k in range(1, n_step):
        index = (torch.arange(steps, device=reward.device) + k).clamp(max=steps - 1)
        going = window & (time + k < steps)
        adding = earning & going
        total = total + gamma**k * reward[:, index] * adding
        last = torch.where(going, time + k, last)
        window = going & ~stop[:, index]
        earning = adding & ~done[:, index]
    for key in ("observation", "features", "done", "terminated"):
        value = following[key]
        index = last.reshape(*last.shape[:3], *([1] * (value.ndim - 3)))
        following[key] = value.gather(1, index.expand_as(value))
    following["reward"] = total
    return {**entries, "next": following, "steps_to_next_obs": last - time + 1}


def _entries(batch: TensorDictBase, group: str, n_step: int, gamma: float, team: bool) -> dict:
    """The step entries of ``group`` (:func:`_step_entries`), with ``n_step``-step returns
    where asked (a ``[B, T]`` batch)."""
    if n_step > 1 and batch.ndim != 2:
        raise ValueError(
            f"n-step returns need a [B, T] collector batch, got {tuple(batch.batch_size)}."
        )
    entries = _step_entries(batch.get(group), batch.get(("next", group)))
    if n_step > 1:
        entries = n_step_entries(entries, n_step=n_step, gamma=gamma, team=team)
    return entries


def team_transitions(
    batch: TensorDictBase, group: str, *, n_step: int = 1, gamma: float = 1.0
) -> TensorDict:
    """Team transitions ``[M]`` (joint/CTDT mode) from a collector batch.

    Returns a TensorDict with ``(group, "observation")`` ``[M, n, C, S, S]``,
    ``(group, "features")`` ``[M, n, F]``, ``(group, "action")`` ``[M, n]``,
    ``(group, "mask")`` ``[M, n]`` (agent active at t) and ``("next", group, key)`` for
    ``observation``, ``features``, ``reward`` ``[M, n, 1]``, ``done`` and ``terminated``
    ``[M, n, 1]`` (per agent: the episode ended or the agent became inactive). Steps where no
    agent of the group is active are dropped. With ``n_step > 1`` (a ``[B, T]`` batch): the
    team's ``n_step``-step windows (:func:`n_step_entries` with ``team=True``) and
    ``(group, "steps_to_next_obs")`` ``[M, n, 1]``.
    """
    entries = _entries(batch, group, n_step, gamma, team=True)
    following = entries.pop("next")
    out = TensorDict(
        {group: entries, "next": {group: following}},
        batch_size=batch.batch_size,
        device=batch.device,
    ).reshape(-1)
    return out[out.get((group, "mask")).any(-1)]


def agent_transitions(
    batch: TensorDictBase, group: str, *, n_step: int = 1, gamma: float = 1.0
) -> TensorDict:
    """Agent transitions ``[N]``, one per agent-step where the agent was active at t.

    Keys: ``observation`` ``[N, C, S, S]``, ``features`` ``[N, F]``, ``action`` ``[N]``,
    ``agent_index`` ``[N]``, ``("next", key)`` for ``observation``, ``features``, ``reward``
    ``[N, 1]``, ``done`` and ``terminated`` ``[N, 1]``. With ``n_step > 1`` (a ``[B, T]``
    batch) the transitions carry ``n_step``-step returns discounted by ``gamma`` and
    ``steps_to_next_obs`` ``[N, 1]`` (:func:`n_step_entries`).
    """
    entries = _entries(batch, group, n_step, gamma, team=False)
    mask = entries.pop("mask")
    per_agent = TensorDict(entries, batch_size=mask.shape, device=batch.device)
    per_agent.set("agent_index", torch.arange(mask.shape[-1], device=mask.device).expand_as(mask))
    return per_agent[mask]


def _sequence_steps(batch: TensorDictBase, length: int) -> tuple[int, torch.Tensor]:
    """Windows per sub-env of a ``[B, T]`` batch cut into sequences of ``length`` steps, and the
    root ``is_init`` ``[B, T]`` (the batch's first step counts as a start where it is missing)."""
    if batch.ndim != 2:
        raise ValueError(f"sequence replay needs a [B, T] collector batch, got {batch.batch_size}.")
    steps = batch.shape[1]
    if length < 1 or steps % length:
        raise ValueError(
            f"sequence length must divide the batch's {steps} steps per sub-env, got {length}."
        )
    is_init = batch.get("is_init", None)
    if is_init is None:
        is_init = torch.zeros(batch.shape, dtype=torch.bool, device=batch.device)
        is_init[:, 0] = True
    return steps // length, is_init.reshape(batch.shape).bool()


def agent_sequences(
    batch: TensorDictBase,
    group: str,
    *,
    length: int,
    state_key: str = "rnn_state",
    n_step: int = 1,
    gamma: float = 1.0,
) -> TensorDict:
    """Each agent's steps of a collector batch ``[B, T]`` cut into sequences ``[M, length]``
    (sequence replay for a recurrent policy whose state ``(group, state_key)`` the batch holds).

    Sub-env ``b``'s agent ``i`` gives the steps ``[k * length, (k + 1) * length)`` of the batch,
    for every ``k`` (``T`` must be a multiple of ``length``); a sequence may span an episode
    start, which its ``is_init`` marks. Keys per step: ``observation``, ``features``,
    ``action``, ``is_init`` (the root ``is_init``; the batch's first step counts as a start
    where it is missing), ``mask`` (agent active at t, as :func:`agent_transitions` keeps) and
    ``("next", key)`` for ``observation``, ``features``, ``reward``, ``done``, ``terminated``
    (per agent, as :func:`team_transitions`); per sequence: ``state_key`` ``[M, H]``, the
    policy's state before the sequence's first step, and ``agent_index``. Sequences in which the
    agent is never active are dropped. With ``n_step > 1`` each step's ``next`` entries are
    :func:`n_step_entries`'s windows over its own sequence (cut at the sequence's last step,
    so that the state a bootstrap needs is rebuilt from the sequence alone) and the step holds
    ``steps_to_next_obs`` ``[M, length, 1]``.
    """
    windows, is_init = _sequence_steps(batch, length)
    current = batch.get(group)
    entries = _step_entries(current, batch.get(("next", group)))
    mask = entries["mask"]
    n_agents = mask.shape[-1]
    entries["is_init"] = is_init.unsqueeze(-1).expand_as(mask)
    steps_td = TensorDict(entries, batch_size=mask.shape, device=batch.device)
    # [B, T, n] -> [B, n, T] -> [B, n, T / length, length] -> [M, length]
    per_agent = steps_td.transpose(1, 2).contiguous()
    sequences = per_agent.reshape(-1, length)
    sequences.batch_size = sequences.batch_size[:1]
    state = current.get(state_key).transpose(1, 2)[:, :, ::length]
    sequences.set(state_key, state.reshape(-1, state.shape[-1]))
    agent_index = torch.arange(n_agents, device=batch.device).view(1, n_agents, 1)
    sequences.set("agent_index", agent_index.expand(batch.shape[0], n_agents, windows).reshape(-1))
    sequences = sequences[sequences.get("mask").any(-1)]
    if n_step > 1:
        _sequence_n_step(sequences, n_step=n_step, gamma=gamma)
    return sequences


def _sequence_n_step(sequences: TensorDict, *, n_step: int, gamma: float) -> None:
    """:func:`n_step_entries` over the steps of each sequence ``[M, L]`` (one agent each), in
    place."""
    following = sequences.get("next")
    keys = ("observation", "features", "reward", "done", "terminated")
    entries = {"next": {key: following.get(key).unsqueeze(2) for key in keys}}
    windows = n_step_entries(entries, n_step=n_step, gamma=gamma)
    for key in keys:
        following.set(key, windows["next"][key].squeeze(2))
    sequences.set("steps_to_next_obs", windows["steps_to_next_obs"].squeeze(2))


def team_sequences(
    batch: TensorDictBase, group: str, *, length: int, state_key: str = "rnn_state"
) -> TensorDict:
    """The team's steps of a collector batch ``[B, T]`` cut into sequences ``[M]`` of
    ``length`` team transitions (sequence replay for a team learner whose agents' recurrent
    state ``(group, state_key)`` ``[B, T, n, H]`` the batch holds: MADDPG's stateful actors).

    Sub-env ``b`` gives the steps ``[k * length, (k + 1) * length)``, for every ``k``. Per step
    (``[M, length, ...]``): :func:`team_transitions`'s ``(group, key)`` and
    ``("next", group, key)`` entries and the root ``is_init`` ``[M, length]`` (as
    :func:`agent_sequences`); per sequence: ``state_key`` ``[M, n, H]``, the agents' states
    before its first step. Sequences in which no agent is ever active are dropped.
    """
    _, is_init = _sequence_steps(batch, length)
    current = batch.get(group)
    entries = _step_entries(current, batch.get(("next", group)))
    following = entries.pop("next")
    steps_td = TensorDict(
        {group: entries, "next": {group: following}, "is_init": is_init},
        batch_size=batch.shape,
        device=batch.device,
    )
    sequences = steps_td.reshape(-1, length)
    sequences.batch_size = sequences.batch_size[:1]
    state = current.get(state_key)[:, ::length]
    sequences.set(state_key, state.reshape(-1, *state.shape[2:]))
    return sequences[sequences.get((group, "mask")).flatten(1).any(-1)]
