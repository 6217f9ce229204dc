"""Which learner drives each group of an env, and the one policy that acts for all of them.

- Formation and generic envs: every group gets its own learner built from ``algo``.
- Two-team envs (``red``/``blue``): ``red`` learns with ``algo``; the second is chosen by
  ``opponent``: ``self`` (its own learner from ``algo``, its own network, memory and optimizer:
  self-play as chapter 4), ``random`` or ``scripted`` (the ``algo`` entries of those names,
  which learn nothing), or the path of an earlier run directory (its team of the same side when
  that one learned by self-play, else its first team, loaded from its ``checkpoint.pt`` and
  frozen: :func:`build_frozen`), or ``self+scripted`` / ``self+random`` /
  ``self+scripted+random``: self-play in most sub-envs and those bots in the first
  ``ceil(opponent_mix * B)`` of the ``B`` sub-envs, split between them (:class:`MixedOpponent`),
  or ``scripted+random``: the two bots, the first half of the sub-envs each (:class:`BotMix`;
  an evaluation opponent that scores a team against both yardsticks at once).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase, TensorDictSequential
from torchrl.envs import EnvBase

from phalanx.algorithms import ALGOS, FixedPolicyLearner
from phalanx.checkpoint import selected_checkpoint
from phalanx.config import BOT_MIXES, load, training_opponent
from phalanx.modules.assist import make_assist

BATTLE_GROUPS = ("red", "blue")
#: training opponents that mix self-play with bots: ``self+<bot>[+<bot>]`` -> the bots' ``algo``
#: names, which split the bot sub-envs between them in this order.
MIXED_OPPONENTS = {
    "self+scripted": ("scripted",),
    "self+random": ("random",),
    "self+scripted+random": ("scripted", "random"),
}
BUILTIN_OPPONENTS = ("self", "random", "scripted", *MIXED_OPPONENTS, *BOT_MIXES)
#: opponents whose second team is a learner built from ``algo`` (its state is in checkpoints).
SELF_PLAY = ("self", *MIXED_OPPONENTS)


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


def _n_bot_envs(num_envs: int, fraction: float) -> int:
    return math.ceil(fraction * num_envs)


def bot_envs(num_envs: int, fraction: float, device: torch.device | str = "cpu") -> torch.Tensor:
    """``[num_envs]`` bool: the first ``ceil(fraction * num_envs)`` sub-envs (the bots')."""
    return torch.arange(num_envs, device=device) < _n_bot_envs(num_envs, fraction)


def bot_index(
    num_envs: int, fraction: float, n_bots: int, device: torch.device | str = "cpu"
) -> torch.Tensor:
    """``[num_envs]`` int64: which bot plays each sub-env, ``-1`` for self-play. The bot
    sub-envs of :func:`bot_envs` are split into ``n_bots`` consecutive blocks, as even as the
    count allows (the first bots get the larger blocks)."""
    n_bot_envs = _n_bot_envs(num_envs, fraction)  # a Python int: no device sync per step
    index = torch.arange(num_envs, device=device)
    return torch.where(index < n_bot_envs, index * n_bots // max(n_bot_envs, 1), -1)


class MaskedPolicy(TensorDictModuleBase):
    """Runs the ``bots`` and ``learned`` on the whole batch ``[B]`` and keeps each bot's
    ``(group, "action")`` ``[B, n]`` in its sub-envs of :func:`bot_index`, the learner's in the
    others (the learner's other outputs, e.g. action values, stay as it wrote them)."""

    def __init__(
        self,
        *,
        group: str,
        learned: TensorDictModuleBase,
        bots: list[TensorDictModuleBase],
        fraction: float,
    ) -> None:
        super().__init__()
        self.group, self.learned, self.fraction = group, learned, fraction
        self.bots = torch.nn.ModuleList(bots)
        keys = [key for bot in bots for key in bot.in_keys]
        self.in_keys = list(dict.fromkeys([*learned.in_keys, *keys]))
        keys = [key for bot in bots for key in bot.out_keys]
        self.out_keys = list(dict.fromkeys([*learned.out_keys, *keys]))

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        key = (self.group, "action")
        bot_actions = [bot(tensordict).get(key).clone() for bot in self.bots]
        tensordict = self.learned(tensordict)
        action = tensordict.get(key)
        which = bot_index(action.shape[0], self.fraction, len(self.bots), action.device)
        which = which.reshape(-1, *([1] * (action.dim() - 1)))
        for index, bot_action in enumerate(bot_actions):
            action = torch.where(which == index, bot_action, action)
        tensordict.set(key, action)
        return tensordict


#: state keys of :class:`MixedOpponent` that are its bots', not its learner's.
MIX_STATE_KEYS = ("mix_bot", "mix_bots")


class MixedOpponent:
    """``opponent=self+scripted`` (or ``self+random``, ``self+scripted+random``): the second
    team's self-play ``learner`` acts in most sub-envs, the ``bots`` in the first
    ``ceil(fraction * B)``, split between them (:class:`MaskedPolicy`).

    Only the self-play sub-envs' transitions go into the learner's memory (the bots' actions
    are not the learner's). ``state_dict`` is the learner's (so a ``self`` run can continue
    with ``self+scripted`` and back) plus the bots' generators under ``"mix_bots"``.
    """

    trains = True

    def __init__(self, *, learner, bots: list, fraction: float) -> None:
        self.group, self.learner, self.bots = learner.group, learner, list(bots)
        self.fraction = fraction

    def policy(self, explore: bool) -> TensorDictModuleBase:
        return MaskedPolicy(
            group=self.group,
            learned=self.learner.policy(explore=explore),
            bots=[bot.policy(explore=explore) for bot in self.bots],
            fraction=self.fraction,
        )

    def eval_policy(self, env: EnvBase) -> TensorDictModuleBase:
        """The mix, greedy: the learner's evaluation policy where it plays, the bots' in
        their sub-envs."""
        return MaskedPolicy(
            group=self.group,
            learned=self.learner.eval_policy(env),
            bots=[bot.eval_policy(env) for bot in self.bots],
            fraction=self.fraction,
        )

    def extend(self, batch: TensorDictBase) -> None:
        """Store the self-play sub-envs of a ``[B, T]`` batch."""
        keep = ~bot_envs(batch.batch_size[0], self.fraction, batch.device)
        if bool(keep.any()):
            self.learner.extend(batch[keep])

    def update(self, frames_seen: int) -> dict[str, float]:
        return self.learner.update(frames_seen)

    def check_batch(self, steps: int) -> None:
        self.learner.check_batch(steps)

    def clear_memory(self) -> None:
        self.learner.clear_memory()

    def state_dict(self, replay: bool = True) -> dict[str, Any]:
        bots = [bot.state_dict() for bot in self.bots]
        return {**self.learner.state_dict(replay), "mix_bots": bots}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        state = {k: v for k, v in state_dict.items() if k not in MIX_STATE_KEYS}
        self.learner.load_state_dict(state)
        # "mix_bot": one bot's state, as checkpoints before "mix_bots" hold it.
        bot_states = state_dict.get("mix_bots") or [state_dict.get("mix_bot")]
        for bot, bot_state in zip(self.bots, bot_states, strict=False):
            if bot_state is not None:
                bot.load_state_dict(bot_state)


def _check_supported(algo, env: EnvBase, name: str) -> None:
    if not algo.supports_env(env):
        raise ValueError(
            f"algo={name} does not support this env (groups {list(env.group_map)}); "
            "pick another algo or env."
        )


def build_frozen(run_dir: str | Path, *, group: str, device: torch.device, seed: int):
    """A trained team of the run in ``run_dir``, as the learner of ``group`` (not trained).

    The run's own ``group`` when that team learned by self-play to the end of the run (so a
    second team plays from the side it trained on), else the run's first team. The learner is
    built on that run's own env (one sub-env), so its networks have the sizes they were trained
    with; its policy then acts on any env with the same view and features (per-agent and shared
    networks handle other agent counts). With the run's ``eval.select=best``, the selected
    networks (:func:`~phalanx.checkpoint.selected_checkpoint`).
    """
    checkpoint = selected_checkpoint(run_dir, map_location=device)
    saved = load(Path(run_dir) / "config.yaml")
    source_env = OmegaConf.to_object(saved.env).build(num_envs=1, device=device, seed=seed)
    algo = OmegaConf.to_object(saved.algo)
    learner = algo.build(env=source_env, group=group, device=device, seed=seed)
    states = checkpoint["learners"]
    last_opponent, _ = training_opponent(saved, checkpoint["frames"])
    source = group if group in states and last_opponent in SELF_PLAY else next(iter(states))
    learner.load_state_dict({k: v for k, v in states[source].items() if k not in MIX_STATE_KEYS})
    return learner


def _opponent(opponent: str, *, env: EnvBase, group: str, device, seed: int):
    """The learner of the second team for a bot or run-directory ``opponent``."""
    if opponent in MIXED_OPPONENTS:
        raise ValueError(
            f"opponent {opponent!r} is a training opponent; evaluate against 'self', "
            "'random', 'scripted', 'scripted+random' or a run directory."
        )
    if opponent in BOT_MIXES:
        bots = [
            _opponent(name, env=env, group=group, device=device, seed=seed + 100 * k)
            for k, name in enumerate(BOT_MIXES[opponent])
        ]
        return BotMix(group=group, bots=bots, names=BOT_MIXES[opponent])
    if opponent in BUILTIN_OPPONENTS:
        bot = ALGOS[opponent]()
        _check_supported(bot, env, f"{opponent} (as opponent)")
        return bot.build(env=env, group=group, device=device, seed=seed)
    if not Path(opponent).is_dir():
        raise ValueError(
            f"opponent must be one of {BUILTIN_OPPONENTS} or a run directory, got {opponent!r}."
        )
    return build_frozen(opponent, group=group, device=device, seed=seed)


def build_learners(
    env: EnvBase,
    *,
    algo_cfg: DictConfig,
    algo_name: str,
    opponent: str,
    device: torch.device,
    seed: int,
    source_env: EnvBase | None = None,
    opponent_mix: float = 0.5,
) -> dict:
    """``group -> GroupLearner`` for every group of ``env`` (module docstring for the rules).

    ``source_env`` (default ``env``) is the env the ``algo`` learners are built on: evaluation
    passes the training env so that networks keep their trained sizes on a larger grid or team.
    Bots are always built on ``env``. ``opponent_mix``: the bot's share of the sub-envs with
    ``opponent=self+scripted``, ``self+random`` or ``self+scripted+random``.
    """
    algo = OmegaConf.to_object(algo_cfg)
    source_env = env if source_env is None else source_env
    _check_supported(algo, source_env, algo_name)
    learners = {}
    for index, group in enumerate(ordered_groups(env)):
        group_seed = seed + 1000 * index
        second = env_task(env) == "battle" and index == 1
        if second and opponent not in SELF_PLAY:
            learners[group] = _opponent(
                opponent, env=env, group=group, device=device, seed=group_seed
            )
            continue
        learners[group] = algo.build(env=source_env, group=group, device=device, seed=group_seed)
        if second and opponent in MIXED_OPPONENTS:
            bots = [
                _opponent(name, env=env, group=group, device=device, seed=group_seed + 100 * k)
                for k, name in enumerate(MIXED_OPPONENTS[opponent])
            ]
            learners[group] = MixedOpponent(
                learner=learners[group], bots=bots, fraction=opponent_mix
            )
    return learners


def load_learner_state(learner, state: dict, *, group: str) -> None:
    """``learner.load_state_dict(state)``; a state that does not fit (networks or memories of
    other sizes: another env or algorithm setting than the checkpoint's) is one sentence."""
    try:
        learner.load_state_dict(state)
    except (RuntimeError, KeyError, ValueError, TypeError) as error:
        raise ValueError(
            f"the checkpoint's {group!r} learner does not fit this config "
            f"({type(error).__name__}: its networks or memory were built with other sizes, or "
            "by a Phalanx whose networks' parameters had other names or layouts); "
            "keep the run's own env and algo sizes (evaluate accepts other grids, shapes and "
            "team sizes, not other views)"
        ) from None


class BotMix(FixedPolicyLearner):
    """``opponent=scripted+random``: the first bot plays the first half of the sub-envs (the
    first ``ceil(B / 2)``), the second the rest (:class:`MaskedPolicy`); it learns nothing.
    Its state is the bots' generators (each restarts from the same state when reseeded).
    ``names``: the bots' names, in the order of ``bots`` (:meth:`sub_env_opponents`)."""

    def __init__(self, *, group: str, bots: list, names: tuple[str, ...]) -> None:
        self.bots, self.names = list(bots), tuple(names)
        first, second = (bot.policy(explore=False) for bot in self.bots)
        module = MaskedPolicy(group=group, learned=second, bots=[first], fraction=0.5)
        super().__init__(group=group, module=module)

    def sub_env_opponents(self, num_envs: int) -> list[str]:
        """The name of the bot that plays each of ``num_envs`` sub-envs."""
        module = self.module  # the MaskedPolicy: its first bot in its bot sub-envs
        first = bot_index(num_envs, module.fraction, len(module.bots)).tolist()
        return [self.names[0] if index == 0 else self.names[1] for index in first]

    def state_dict(self, replay: bool = True) -> dict[str, Any]:
        return {"mix_bots": [bot.state_dict() for bot in self.bots]}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        states = state_dict.get("mix_bots") or [state_dict] * len(self.bots)
        for bot, state in zip(self.bots, states, strict=True):
            bot.load_state_dict(state)


def sub_env_opponents(learners: dict, num_envs: int) -> list[str] | None:
    """The opponent of each sub-env when the second team is a mix of bots (:class:`BotMix`),
    for per-opponent scores (:func:`~phalanx.evaluation.run_episodes`); else ``None``."""
    mixes = [learner for learner in learners.values() if isinstance(learner, BotMix)]
    return mixes[0].sub_env_opponents(num_envs) if mixes else None


@dataclass
class Teams:
    """Who drives each group of a run (:func:`build_teams`)."""

    learners: dict
    """``group -> GroupLearner`` of training."""
    trained: list[str]
    """The groups whose learner trains."""
    frozen: tuple[str, ...]
    """The groups that act greedily and never train (an earlier run as the opponent)."""
    eval_learners: dict
    """``learners`` with ``eval.opponent`` as the second team (the evaluation's)."""
    opponent: str
    """The training opponent now (``opponent`` or the ``opponent_schedule`` phase)."""


def build_teams(
    cfg: DictConfig,
    *,
    env: EnvBase,
    eval_env: EnvBase,
    algo_name: str,
    device: torch.device,
    frames: int = 0,
    source_env: EnvBase | None = None,
) -> Teams:
    """The teams of a run after ``frames`` frames (the opponent of that curriculum phase);
    the learners' networks sized for ``source_env`` (default ``env``)."""
    opponent, opponent_mix = training_opponent(cfg, frames)
    learners = build_learners(
        env,
        algo_cfg=cfg.algo,
        algo_name=algo_name,
        opponent=opponent,
        device=device,
        seed=cfg.seed,
        source_env=source_env,
        opponent_mix=opponent_mix,
    )
    frozen = frozen_groups(env, opponent)
    eval_learners = with_opponent(
        learners,
        cfg.eval.opponent,
        env=eval_env,
        device=device,
        seed=cfg.seed + cfg.eval.seed_offset,
    )
    return Teams(
        learners=learners,
        trained=trained_groups(learners, frozen=frozen),
        frozen=frozen,
        eval_learners=eval_learners,
        opponent=opponent,
    )


def with_opponent(
    learners: dict, opponent: str | None, *, env: EnvBase, device: torch.device, seed: int
) -> dict:
    """``learners`` with the second team replaced by ``opponent`` (a bot or a run directory),
    built on ``env``; unchanged when ``opponent`` is ``None`` or ``self`` or ``env`` has one
    team."""
    if opponent in (None, "self") or env_task(env) != "battle":
        return learners
    second = ordered_groups(env)[1]
    replaced = dict(learners)
    replaced[second] = _opponent(opponent, env=env, group=second, device=device, seed=seed)
    return replaced


def frozen_groups(env: EnvBase, opponent: str) -> tuple[str, ...]:
    """The second team when it is an earlier run (it acts greedily and never trains)."""
    if env_task(env) == "battle" and opponent not in BUILTIN_OPPONENTS:
        return (ordered_groups(env)[1],)
    return ()


def trained_groups(learners: dict, *, frozen: tuple[str, ...] = ()) -> list[str]:
    """Groups whose learner trains (``.trains``) and is not a frozen earlier run."""
    return [group for group, learner in learners.items() if learner.trains and group not in frozen]


def joint_policy(
    learners: dict,
    *,
    explore: bool,
    greedy: tuple[str, ...] = (),
    assist: str = "none",
    env: EnvBase | None = None,
) -> TensorDictModuleBase:
    """One module running every group's policy in turn (each writes ``(group, "action")``).

    Groups in ``greedy`` act without exploration even when ``explore`` is True (frozen
    opponents). Without exploration and with ``env`` (evaluations) each learner plays its
    ``eval_policy`` for ``env`` (CTDT: the decentralized test phase). ``assist`` wraps every
    group's policy in that hand-written rule for ``env`` (the env it acts on:
    :func:`phalanx.modules.assist.make_assist`).
    """

    def policy(group: str, learner) -> TensorDictModuleBase:
        if explore or env is None:
            return learner.policy(explore=explore and group not in greedy)
        return learner.eval_policy(env)

    return TensorDictSequential(
        *[
            make_assist(policy(group, learner), kind=assist, env=env, group=group)
            for group, learner in learners.items()
        ]
    )
