"""Deterministic evaluation episodes, shared by training and ``phalanx evaluate``.

:func:`run_episodes` plays whole episodes on a batched env (each sub-env plays one episode per
round; sub-envs that finish early wait for the others without being reset) and returns the
summary fields of DESIGN.md:

- formation (root ``coverage``): ``coverage``, ``success_rate``, ``return``, ``steps``;
- battle (groups ``red`` and ``blue``, the first one scored): ``win_rate``, ``alive_ratio``,
  ``return``, ``steps``;
- any other env: ``return``, ``steps``.

``return`` is the mean over episodes of the scored agents' episode return, averaged over those
agents (per agent, so teams of different sizes compare); ``team_return`` is the same summed over
the team. ``steps`` is the episode length. ``alive_ratio`` is the thesis's phi = v / w (figure
4.6): v living agents of the scored team and w of the opponent at the episode end; when the
opponent has no living agent it counts as one (phi = v / max(w, 1)), so wiping out the opponent
with v survivors scores v, and 0 survivors on both sides scores 0. Each field ``x`` also comes
with ``x_std`` (over episodes); ``episodes`` says how many were played.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import EnvBase, ExplorationType, set_exploration_type
from torchrl.envs.utils import step_mdp

BATTLE_GROUPS = ("red", "blue")
#: the summary fields, in the order they are reported.
SUMMARY_ORDER = ("coverage", "success_rate", "win_rate", "alive_ratio", "return", "steps")


def env_task(env: EnvBase) -> str:
    """``"formation"``, ``"battle"`` or ``"generic"``, from the env's keys."""
    if "coverage" in env.observation_spec:
        return "formation"
    if set(env.group_map) == set(BATTLE_GROUPS):
        return "battle"
    return "generic"


def ordered_groups(env: EnvBase) -> list[str]:
    """The env's groups, ``red`` then ``blue`` for two-team envs (the first one is scored)."""
    return list(BATTLE_GROUPS) if env_task(env) == "battle" else list(env.group_map)


def scored_groups(env: EnvBase) -> list[str]:
    """Groups whose return is reported: ``red`` in battle, every group otherwise."""
    groups = ordered_groups(env)
    return groups[:1] if env_task(env) == "battle" else groups


@contextlib.contextmanager
def seeded_evaluation(learners: dict, seed: int, device: torch.device) -> Iterator[None]:
    """Make an evaluation repeatable: inside, torch's global RNG is seeded with ``seed`` (and
    restored afterwards, so evaluating leaves the training stream alone), and every learner that
    does not train (bots) restarts its own generator from ``seed``."""
    devices = [device] if device.type == "cuda" else []
    with torch.random.fork_rng(devices=devices):
        torch.manual_seed(seed)
        state = torch.Generator(device=device).manual_seed(seed).get_state()
        for learner in learners.values():
            if not learner.trains:
                learner.load_state_dict({"generators": {str(device): state}})
        yield


def _alive(td: TensorDictBase, group: str, batch: int) -> torch.Tensor:
    """``[B]`` living agents of ``group`` (root ``n_alive_<group>`` or the ``alive`` flags)."""
    key = f"n_alive_{group}"
    if key in td:
        return td.get(key).reshape(batch).float()
    return td.get((group, "alive")).reshape(batch, -1).float().sum(-1)


def final_metrics(task: str, td: TensorDictBase, groups: list[str]) -> dict[str, torch.Tensor]:
    """Per sub-env ``[B]`` metrics at an episode end (``td`` is the ``next`` tensordict).

    ``groups`` are all the env's groups, in order (battle: the scored team first).
    """
    batch = td.batch_size[0]
    if task == "formation":
        return {
            "coverage": td.get("coverage").reshape(batch).float(),
            "success": td.get("success").reshape(batch).float(),
        }
    if task == "battle":
        own, other = _alive(td, groups[0], batch), _alive(td, groups[1], batch)
        won = td.get("winner").reshape(batch) == 1 if "winner" in td else own > other
        return {"win": won.float(), "alive_ratio": own / other.clamp_min(1.0)}
    return {}


def _team_reward(td: TensorDictBase, groups: list[str], batch: int) -> torch.Tensor:
    """``[B]`` sum over the scored agents of this step's reward."""
    return sum(td.get((group, "reward")).reshape(batch, -1).sum(-1) for group in groups)


def _play_round(
    env: EnvBase, policy: TensorDictModuleBase, max_steps: int, record_every: int
) -> tuple[dict[str, torch.Tensor], list[np.ndarray]]:
    """One episode per sub-env: ``[B]`` tensors of ``team_return``, ``steps`` and final metrics."""
    task, groups = env_task(env), scored_groups(env)
    batch = env.batch_size[0]
    done = torch.zeros(batch, dtype=torch.bool, device=env.device)
    totals = {"team_return": torch.zeros(batch, device=env.device)}
    totals["steps"] = torch.zeros(batch, device=env.device)
    final: dict[str, torch.Tensor] = {}
    td = env.reset()
    frames = [env.render(0)] if record_every else []
    for step in range(max_steps):
        td = env.step(policy(td))
        nxt = td.get("next")
        active = (~done).float()
        totals["team_return"] += _team_reward(nxt, groups, batch) * active
        totals["steps"] += active
        ends = nxt.get("done").reshape(batch) & ~done
        if record_every and not done[0] and (step % record_every == 0 or ends[0]):
            frames.append(env.render(0))
        for name, value in final_metrics(task, nxt, ordered_groups(env)).items():
            final[name] = torch.where(done, final[name], value) if name in final else value
        done |= ends
        if bool(done.all()):
            break
        td = step_mdp(td)
    return {**totals, **final}, frames


def run_episodes(
    env: EnvBase,
    policy: TensorDictModuleBase,
    episodes: int,
    record_frames: bool = False,
    *,
    max_steps: int = 10_000,
    frame_every: int = 1,
) -> tuple[dict[str, float], list[np.ndarray]]:
    """Play ``episodes`` deterministic episodes (greedy actions) and summarize them.

    Args:
        env: a batched env (``batch_size=[B]``); it is reset at the start of each round of ``B``
            episodes, so seed it beforehand for reproducible numbers.
        policy: writes every group's ``action``; run under ``ExplorationType.DETERMINISTIC``.
        episodes: episodes to play (rounds of ``B``; the last round's extra ones are dropped).
        record_frames: also return the RGB frames ``[H', W', 3]`` uint8 of sub-env 0's first
            episode (``env.render(0)``), the reset frame included.
        max_steps: safety bound on an episode's length when the env never ends one.
        frame_every: record every this many steps (the last frame always), to bound memory.

    Returns:
        ``(fields, frames)``: the summary fields of the module docstring, and the frames.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be a positive integer, got {episodes}.")
    columns: dict[str, list[torch.Tensor]] = {}
    frames: list[np.ndarray] = []
    played = 0
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        while played < episodes:
            record_every = frame_every if record_frames and not frames else 0
            values, round_frames = _play_round(env, policy, max_steps, record_every)
            frames.extend(round_frames)
            keep = min(env.batch_size[0], episodes - played)
            for name, value in values.items():
                columns.setdefault(name, []).append(value[:keep].cpu())
            played += keep
    per_episode = {name: torch.cat(parts) for name, parts in columns.items()}
    return summarize(per_episode, n_agents=_n_scored_agents(env)), frames


def _n_scored_agents(env: EnvBase) -> int:
    return sum(len(env.group_map[group]) for group in scored_groups(env))


def summarize(per_episode: dict[str, torch.Tensor], *, n_agents: int) -> dict[str, float]:
    """Mean and std over episodes of each field, under the names of the module docstring
    (the summary fields first, then ``team_return``, the stds and ``episodes``)."""
    renamed = {"success": "success_rate", "win": "win_rate"}
    columns = {renamed.get(name, name): values.double() for name, values in per_episode.items()}
    columns["return"] = columns["team_return"] / max(n_agents, 1)
    order = [name for name in SUMMARY_ORDER if name in columns]
    order += [name for name in columns if name not in order]
    fields = {name: float(columns[name].mean()) for name in order}
    fields.update({f"{name}_std": float(columns[name].std(unbiased=False)) for name in order})
    fields["episodes"] = float(len(columns["steps"]))
    return fields
