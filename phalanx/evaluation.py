"""Deterministic evaluation episodes, shared by training and ``phalanx evaluate``, and that
command itself.

:func:`run_episodes` plays whole episodes on a batched env (each sub-env plays one episode per
round; sub-envs that finish early wait for the others without being reset) and returns the
summary fields:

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
with ``x_std`` (over episodes); ``episodes`` says how many were played. Against a mix of bots
(``opponent=scripted+random``) each field also comes per bot, ``x_vs_<bot>`` (no std), with
``episodes_vs_<bot>``.

Formation evaluations also say what the agents did while they were still looking for a
landmark (each a per-episode rate, then averaged; :func:`behaviour_counts`): ``blind_share``,
the share of the uncommitted agents' steps with no free landmark of their team in view;
``blind_stay`` and ``blind_straight``, of those steps the share in which the agent stayed
where it was and the share in which it repeated its last move (the greedy bot walks straight
on: about 0 and 0.9); ``blocked_moves``, the share of chosen moves that failed (a wall, an
agent, a lost contest).

Two optional records (thesis figures 5.9-5.10 and 4.10):

- ``per_step=True`` adds curves, lists of floats with one value per step ``1..T`` (``T`` the
  longest episode played), each the mean over episodes of the value after that step; an episode
  that ended keeps its final value. Formation: ``coverage_by_step``; battle: ``alive_by_step``
  (living agents of the scored team / its size). Curves have no ``_std`` twin.
- ``visits=True`` adds ``visits``: ``{group: [H][W] list}``, the density (sums to 1 per group,
  all zeros if no agent was ever counted) of the cells where the group's *acting* agents stood
  after each step, summed over all steps and episodes: in battle the living agents, in
  formation the agents not committed yet (a committed agent counts on the step it arrives on
  its landmark, not while it sits there, so the map shows the paths rather than the final
  pattern). Needs an env with a ``positions`` accessor (FormationEnv, BattleEnv). It is not
  JSON-summary material: callers pop it (``phalanx evaluate`` writes it to an ``.npz``).

``phalanx evaluate <run_dir> [overrides]`` (:func:`evaluate_run`) plays such episodes with a
trained run. The checkpoint's learners are rebuilt on the run's own training env (so the
networks keep their trained sizes) and their greedy policies act on the evaluation env, which
overrides may change: ``env.height=40 env.width=40 env.shape=x env.n_agents=120
env.max_steps=200`` evaluates zero-shot on a larger grid, another shape and more agents
(per-agent networks: agent ``i`` uses network ``i mod n_trained``; shared networks: the same
network for all; joint networks are applied to chunks of the trained agent count).

Options besides ``env.*`` (and any other config key, checked against the schema, e.g.
``assist=search`` to evaluate a policy with an assist it was trained without):
``episodes=N`` (default ``eval.final_episodes``), ``opponent=self|random|scripted|<run_dir>``
(two-team envs; default ``eval.opponent``, else the training opponent; ``self`` = the run's
own second team, or a mirror of its first team when that one was a bot), ``gif=true``
(write ``eval.gif``), ``tag=<name>`` (write ``eval_<name>.json`` / ``eval_<name>.gif``
instead, e.g. one per zero-shot shape; ``phalanx report`` shows every tag as columns),
``heatmap=true`` (also record where each group's acting agents stand: ``<stem>_visits.npz``,
one ``[H, W]`` density per group, and ``<stem>_heatmap.png``, one panel per group; the thesis's
figure 4.10). ``<stem>`` is ``eval`` or ``eval_<tag>``.

The JSON always carries the per-step curve of the episodes (``coverage_by_step`` or
``alive_by_step``, above; figures 5.9-5.10), which
``phalanx report`` draws as ``report_steps.png``.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import EnvBase, ExplorationType, set_exploration_type
from torchrl.envs.utils import step_mdp

from phalanx.algorithms import group_dims
from phalanx.checkpoint import checkpoint_path, selected_checkpoint
from phalanx.config import eval_env_node, eval_num_envs, load, validate
from phalanx.runtime import resolve_device, seed_everything
from phalanx.teams import (
    SELF_PLAY,
    build_learners,
    env_task,
    joint_policy,
    load_learner_state,
    ordered_groups,
    scored_groups,
    sub_env_opponents,
)

#: the summary fields, in the order they are reported.
SUMMARY_ORDER = ("coverage", "success_rate", "win_rate", "alive_ratio", "return", "steps")
#: ``eval.select=best`` scores an evaluation by the first of these it reports.
SELECTION_ORDER = ("coverage", "success_rate", "win_rate", "return")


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


def _acting(task: str, td: TensorDictBase, group: str, batch: int) -> torch.Tensor:
    """``[B, n]`` agents of ``group`` still acting: not committed (formation), else living."""
    if task == "formation":
        return ~td.get((group, "committed")).reshape(batch, -1)
    return td.get((group, "alive")).reshape(batch, -1)


def step_values(env: EnvBase, td: TensorDictBase) -> dict[str, torch.Tensor]:
    """``[B]`` values of the per-step curves after one step (``td`` is the ``next`` tensordict):
    ``coverage_by_step`` (formation) or ``alive_by_step`` (battle), none for other envs."""
    task, batch = env_task(env), td.batch_size[0]
    if task == "formation":
        return {"coverage_by_step": td.get("coverage").reshape(batch).float()}
    if task == "battle":
        scored = scored_groups(env)[0]
        return {"alive_by_step": _alive(td, scored, batch) / len(env.group_map[scored])}
    return {}


def behaviour_counts(td: TensorDictBase, groups: list[str]) -> dict[str, torch.Tensor]:
    """``[B]`` counts of what the formation agents that were acting at the start of a step
    (not committed) did in it (``td``: the step's tensordict, with its ``next``): ``acting``
    agent-steps; ``blind``, those with no free own landmark in view (view plane 2); of these,
    ``blind_stay`` chose to stay and ``blind_straight`` repeated their last move; ``moves``,
    the acting agent-steps that chose a move, ``blocked`` of them ended where they started."""
    batch = td.batch_size[0]
    counts: dict[str, torch.Tensor] = {}
    for group in groups:
        acting = ~td.get((group, "committed")).reshape(batch, -1)
        view = td.get((group, "observation"))
        blind = acting & ~view[..., 2, :, :].flatten(-2).any(-1).reshape(batch, -1)
        action = td.get((group, "action")).reshape(batch, -1)
        moves = action.ne(0)
        still = (td.get((group, "position")) == td.get(("next", group, "position"))).all(-1)
        repeated = action.eq(td.get((group, "last_action")).reshape(batch, -1))
        for name, cells in (
            ("acting", acting),
            ("blind", blind),
            ("blind_stay", blind & ~moves),
            ("blind_straight", blind & moves & repeated),
            ("moves", acting & moves),
            ("blocked", acting & moves & still.reshape(batch, -1)),
        ):
            counts[name] = counts.get(name, 0) + cells.sum(-1)
    return counts


#: the behaviour fields of a formation evaluation: name -> (count, over which count).
BEHAVIOUR_RATES = {
    "blind_share": ("blind", "acting"),
    "blind_stay": ("blind_stay", "blind"),
    "blind_straight": ("blind_straight", "blind"),
    "blocked_moves": ("blocked", "moves"),
}


def behaviour_rates(counts: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """Per episode ``[B]`` rates of :data:`BEHAVIOUR_RATES` from summed
    :func:`behaviour_counts` (0 where the denominator is)."""
    return {
        name: counts[part].float() / counts[whole].clamp_min(1).float()
        for name, (part, whole) in BEHAVIOUR_RATES.items()
    }


def _held(previous: torch.Tensor | None, value: torch.Tensor, done: torch.Tensor) -> torch.Tensor:
    """``value``, except in sub-envs whose episode is ``done``, which keep ``previous``."""
    return value if previous is None else torch.where(done, previous, value)


class VisitCounter:
    """How often an acting agent (see :func:`_acting`) of each group stood on each cell, over
    every step :meth:`add` is given: ``counts`` ``[G * H * W]`` int64, groups in
    :func:`ordered_groups` order (the order of the env's ``positions``), cells row-major."""

    def __init__(self, env: EnvBase) -> None:
        if not hasattr(env, "positions"):
            raise ValueError(
                f"visits need an env with agent positions (FormationEnv, BattleEnv); "
                f"{type(env).__name__} has no 'positions'."
            )
        self.task, self.groups = env_task(env), ordered_groups(env)
        self.height, self.width = env.height, env.width
        sizes = torch.tensor([len(env.group_map[group]) for group in self.groups])
        group_of_agent = torch.repeat_interleave(torch.arange(len(self.groups)), sizes)
        self._offset = (group_of_agent * self.height * self.width).to(env.device)
        cells = len(self.groups) * self.height * self.width
        self.counts = torch.zeros(cells, dtype=torch.int64, device=env.device)

    def add(self, env: EnvBase, td: TensorDictBase, counted: torch.Tensor) -> None:
        """Count the acting agents after one step (``td``: the ``next`` tensordict) of the
        sub-envs ``counted`` ``[B]``."""
        batch = td.batch_size[0]
        positions = env.positions
        index = positions[..., 0] * self.width + positions[..., 1] + self._offset
        acting = torch.cat([_acting(self.task, td, group, batch) for group in self.groups], 1)
        weight = (acting & counted.unsqueeze(1)).long()
        self.counts.scatter_add_(0, index.flatten(), weight.flatten())

    def densities(self) -> dict[str, list[list[float]]]:
        """``{group: [H][W]}``: the counts divided by the group's total (all zeros if none)."""
        grids = self.counts.cpu().double().view(len(self.groups), self.height, self.width)
        grids = grids / grids.sum((1, 2), keepdim=True).clamp_min(1.0)
        return dict(zip(self.groups, grids.tolist(), strict=True))


class _Round:
    """One episode per sub-env, recorded step by step: ``[B]`` ``values`` (``team_return``,
    ``steps``, final metrics), per-step ``curves`` (lists of ``[B]``, when asked) and, into
    ``visits``, the visits of the first ``keep`` sub-envs (the episodes that are kept)."""

    def __init__(
        self, env: EnvBase, *, per_step: bool, visits: VisitCounter | None, keep: int
    ) -> None:
        self.env, self.batch = env, env.batch_size[0]
        self.task, self.groups, self.scored = env_task(env), ordered_groups(env), scored_groups(env)
        self.done = torch.zeros(self.batch, dtype=torch.bool, device=env.device)
        zeros = torch.zeros(self.batch, device=env.device)
        self.values: dict[str, torch.Tensor] = {"team_return": zeros, "steps": zeros.clone()}
        self.curves: dict[str, list[torch.Tensor]] | None = {} if per_step else None
        self.visits = visits
        self.kept = torch.arange(self.batch, device=env.device) < keep
        self.behaviour: dict[str, torch.Tensor] = {}

    def record(self, step: TensorDictBase) -> torch.Tensor:
        """Add one step (``step``: the step's tensordict, with its ``next``); returns ``[B]``
        the episodes it ends."""
        td = step.get("next")
        running = ~self.done
        if self.task == "formation":
            for name, count in behaviour_counts(step, self.scored).items():
                self.behaviour[name] = self.behaviour.get(name, 0) + count * running
        self.values["team_return"] += _team_reward(td, self.scored, self.batch) * running
        self.values["steps"] += running
        for name, value in final_metrics(self.task, td, self.groups).items():
            self.values[name] = _held(self.values.get(name), value, self.done)
        if self.curves is not None:
            for name, value in step_values(self.env, td).items():
                history = self.curves.setdefault(name, [])
                history.append(_held(history[-1] if history else None, value, self.done))
        if self.visits is not None:
            self.visits.add(self.env, td, running & self.kept)
        ends = td.get("done").reshape(self.batch) & running
        self.done |= ends
        return ends

    def per_episode(self) -> dict[str, torch.Tensor]:
        """``[B]`` values of the round's episodes: :attr:`values`, and for formation the
        behaviour rates (:func:`behaviour_rates`)."""
        if not self.behaviour:
            return self.values
        return {**self.values, **behaviour_rates(self.behaviour)}


def _play_round(
    env: EnvBase, policy: TensorDictModuleBase, max_steps: int, record_every: int, played: _Round
) -> list[np.ndarray]:
    """Play one episode per sub-env into ``played``; returns sub-env 0's frames when
    ``record_every`` (every this many steps, and the last one)."""
    td = env.reset()
    frames = [env.render(0)] if record_every else []
    for step in range(max_steps):
        td = env.step(policy(td))
        first_running = record_every and not bool(played.done[0])
        ends = played.record(td)
        if first_running and (step % record_every == 0 or bool(ends[0])):
            frames.append(env.render(0))
        if bool(played.done.all()):
            break
        td = step_mdp(td)
    return frames


def _padded(parts: list[torch.Tensor]) -> torch.Tensor:
    """``[E_i, T_i]`` curves -> ``[sum E_i, max T_i]``, each row padded with its last value."""
    length = max(part.shape[1] for part in parts)
    return torch.cat(
        [torch.cat([part, part[:, -1:].expand(-1, length - part.shape[1])], 1) for part in parts]
    )


def run_episodes(
    env: EnvBase,
    policy: TensorDictModuleBase,
    episodes: int,
    record_frames: bool = False,
    *,
    max_steps: int = 10_000,
    frame_every: int = 1,
    per_step: bool = False,
    visits: bool = False,
    opponents: list[str] | None = None,
) -> tuple[dict, list[np.ndarray]]:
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
        per_step: add the per-step curves (``coverage_by_step`` / ``alive_by_step``).
        visits: add ``visits``, the per-group cell densities (pop it before writing JSON).
        opponents: the opponent of each sub-env (a mix of bots,
            :func:`~phalanx.teams.sub_env_opponents`): adds ``<field>_vs_<opponent>`` for each
            summary field, over that opponent's episodes, and ``episodes_vs_<opponent>`` (a
            round keeps its first sub-envs, so unless ``episodes`` is a multiple of the
            sub-envs the first opponent plays more of them).

    Returns:
        ``(fields, frames)``: the fields of the module docstring (floats, and the lists asked
        for), and the frames.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be a positive integer, got {episodes}.")
    if max_steps < 1:
        raise ValueError(f"max_steps must be a positive integer, got {max_steps}.")
    columns: dict[str, list[torch.Tensor]] = {}
    sub_envs: list[torch.Tensor] = []  # each kept episode's sub-env
    curves: dict[str, list[torch.Tensor]] = {}
    counter = VisitCounter(env) if visits else None
    frames: list[np.ndarray] = []
    played = 0
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        while played < episodes:
            record_every = frame_every if record_frames and not frames else 0
            keep = min(env.batch_size[0], episodes - played)
            round_ = _Round(env, per_step=per_step, visits=counter, keep=keep)
            frames.extend(_play_round(env, policy, max_steps, record_every, round_))
            sub_envs.append(torch.arange(keep))
            for name, value in round_.per_episode().items():
                columns.setdefault(name, []).append(value[:keep].cpu())
            for name, history in (round_.curves or {}).items():
                curves.setdefault(name, []).append(torch.stack(history, 1)[:keep].cpu())
            played += keep
    per_episode = {name: torch.cat(parts) for name, parts in columns.items()}
    n_agents = _n_scored_agents(env)
    fields: dict = summarize(per_episode, n_agents=n_agents)
    sub_env = torch.cat(sub_envs)
    fields.update(per_opponent(per_episode, sub_env, opponents or [], n_agents=n_agents))
    for name, parts in curves.items():
        fields[name] = _padded(parts).double().mean(0).tolist()
    if counter is not None:
        fields["visits"] = counter.densities()
    return fields, frames


def _n_scored_agents(env: EnvBase) -> int:
    return sum(len(env.group_map[group]) for group in scored_groups(env))


def per_opponent(
    per_episode: dict[str, torch.Tensor],
    sub_env: torch.Tensor,
    opponents: list[str],
    *,
    n_agents: int,
) -> dict[str, float]:
    """``<field>_vs_<opponent>``: the summary fields over the episodes of each opponent's
    sub-envs (``opponents[i]`` played sub-env ``i``; ``sub_env`` is each episode's)."""
    fields = {}
    for name in dict.fromkeys(opponents):
        played = torch.tensor([opponents[index] == name for index in sub_env.tolist()])
        if not bool(played.any()):
            continue
        subset = summarize(
            {key: value[played] for key, value in per_episode.items()}, n_agents=n_agents
        )
        fields.update({f"{key}_vs_{name}": subset[key] for key in SUMMARY_ORDER if key in subset})
        fields[f"episodes_vs_{name}"] = subset["episodes"]
    return fields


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


OPTIONS = ("episodes", "opponent", "gif", "tag", "heatmap")


def evaluation_config(
    run_dir: str | Path, overrides: list[str] | tuple[str, ...] = ()
) -> tuple[DictConfig, dict[str, Any]]:
    """``phalanx evaluate``: the run's saved config with ``overrides`` applied, and the
    evaluate-only options.

    The starting env is the run's evaluation env (``env`` with the ``eval.env`` changes);
    ``env.*`` overrides apply on top of it."""
    cfg = load(Path(run_dir) / "config.yaml")
    cfg.env = eval_env_node(cfg)
    cfg.eval.env = {}
    cfg.env_schedule = []  # the evaluation plays the one env the run ended on
    opponent = cfg.eval.opponent or cfg.opponent
    options: dict[str, Any] = {"episodes": cfg.eval.final_episodes, "opponent": opponent}
    options.update(gif=False, tag=None, heatmap=False)
    for override in overrides:
        key, sep, value = override.partition("=")
        if not sep:
            raise ValueError(f"evaluate overrides read key=value, got {override!r}.")
        if key in OPTIONS:
            options[key] = OmegaConf.from_dotlist([override])[key]
        else:
            cfg = OmegaConf.merge(cfg, OmegaConf.from_dotlist([override]))
    cfg.opponent = str(options["opponent"])
    tag = options["tag"]
    if tag is not None and not str(tag).replace("_", "").replace("-", "").isalnum():
        raise ValueError(f"tag must be letters, digits, '-' or '_', got {tag!r}.")
    if not isinstance(options["episodes"], int) or options["episodes"] < 1:
        raise ValueError(f"episodes must be a positive integer, got {options['episodes']!r}.")
    if not isinstance(options["heatmap"], bool):
        raise ValueError(f"heatmap must be true or false, got {options['heatmap']!r}.")
    validate(cfg)
    return cfg, options


def _load_states(learners: dict, checkpoint: dict, *, opponent: str, task: str) -> None:
    """Checkpoint states into the learners built from the run's algo (bots keep theirs)."""
    states = checkpoint["learners"]
    groups = list(learners)  # built in ordered_groups order: the scored team first
    for index, group in enumerate(groups):
        if task == "battle" and index == 1 and opponent not in SELF_PLAY:
            continue
        state = states.get(group) or {}
        if not state and index > 0:
            state = states[groups[0]]
        load_learner_state(learners[group], state, group=group)


#: what a trained network reads per agent: an evaluation env must give the same.
PER_AGENT_INPUT = ("in_channels", "view_size", "n_features", "n_actions")


def check_same_views(trained_on: EnvBase, evaluated_on: EnvBase) -> None:
    """The evaluation env gives every agent the view, features and actions the run's networks
    were trained on (grid, shape and team size may differ); else one sentence."""
    for group in evaluated_on.group_map:
        if group not in trained_on.group_map:
            continue
        trained, evaluated = group_dims(trained_on, group), group_dims(evaluated_on, group)
        for key in PER_AGENT_INPUT:
            if trained[key] != evaluated[key]:
                raise ValueError(
                    f"the run's {group!r} networks read {trained[key]} {key} per agent, the "
                    f"evaluation env gives {evaluated[key]}: overrides may change the grid, the "
                    "shape and the team size, not the view radius, the history or the teams"
                )
    trained = getattr(trained_on, "position_features", None)
    evaluated = getattr(evaluated_on, "position_features", None)
    if trained != evaluated:
        raise ValueError(
            f"the run's networks were trained with env.position_features={trained}, the "
            f"evaluation env has env.position_features={evaluated}: evaluate with the same value"
        )


def evaluate_run(run_dir: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> dict:
    """Evaluate the run in ``run_dir``; writes ``<run_dir>/<stem>.json`` (and the gif and visit
    maps when asked, see the module docstring) and returns the JSON's fields."""
    run_dir = Path(run_dir)
    checkpoint_path(run_dir)
    cfg, options = evaluation_config(run_dir, overrides)
    device = resolve_device(cfg.device)
    checkpoint = selected_checkpoint(run_dir, map_location=device, select=cfg.eval.select)
    seed_everything(cfg.seed)
    saved = load(run_dir / "config.yaml")
    env_cfg = OmegaConf.to_object(cfg.env)
    env = env_cfg.build(
        num_envs=eval_num_envs(cfg),
        device=device,
        seed=cfg.seed + cfg.eval.seed_offset,
    )
    source_env = OmegaConf.to_object(saved.env).build(num_envs=1, device=device, seed=cfg.seed)
    check_same_views(source_env, env)
    algo_name = str(OmegaConf.load(run_dir / "config.yaml").algo_name)
    learners = build_learners(
        env,
        algo_cfg=cfg.algo,
        algo_name=algo_name,
        opponent=cfg.opponent,
        device=device,
        seed=cfg.seed,
        source_env=source_env,
    )
    _load_states(learners, checkpoint, opponent=cfg.opponent, task=env_task(env))
    seed = cfg.seed + cfg.eval.seed_offset
    env.set_seed(seed)
    with seeded_evaluation(learners, seed, device):
        fields, frames = run_episodes(
            env,
            joint_policy(learners, explore=False, assist=cfg.assist, env=env),
            options["episodes"],
            bool(options["gif"]),
            max_steps=env_cfg.episode_limit,
            per_step=True,
            visits=options["heatmap"],
            opponents=sub_env_opponents(learners, env.batch_size[0]),
        )
    stem = "eval" if options["tag"] is None else f"eval_{options['tag']}"
    visits = fields.pop("visits", None)
    if visits is not None:
        write_visits(visits, run_dir, stem)
    if frames:
        from phalanx.envs.render import save_gif

        save_gif(frames, run_dir / f"{stem}.gif", fps=cfg.eval.gif_fps)
    (run_dir / f"{stem}.json").write_text(json.dumps(fields, indent=2) + "\n")
    return fields


def write_visits(visits: dict[str, list], run_dir: Path, stem: str) -> tuple[Path, Path]:
    """``<stem>_visits.npz`` (one ``[H, W]`` density per group) and ``<stem>_heatmap.png``."""
    from phalanx.report import plot_heatmaps

    arrays = {group: np.asarray(grid, dtype=np.float64) for group, grid in visits.items()}
    archive = run_dir / f"{stem}_visits.npz"
    np.savez(archive, **arrays)
    title = f"{run_dir.parent.name}/{run_dir.name} [{stem}]: visit density"
    figure = plot_heatmaps({"": arrays}, run_dir / f"{stem}_heatmap.png", title=title)
    return archive, figure
