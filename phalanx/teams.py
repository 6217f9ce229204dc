"""Which learner drives each group of an env, and the one policy that acts for all of them.

- Formation and generic envs: every group gets its own learner built from ``algo``.
- Two-team envs (``red``/``blue``): ``red`` learns with ``algo``; the second is chosen by
  ``opponent``: ``self`` (its own learner from ``algo``, its own network, memory and optimizer:
  self-play as chapter 4), ``random`` or ``scripted`` (the ``algo`` entries of those names,
  which learn nothing), or the path of an earlier run directory (that run's first team, loaded
  from its ``checkpoint.pt`` and frozen).
"""

from __future__ import annotations

from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf
from tensordict.nn import TensorDictModuleBase, TensorDictSequential
from torchrl.envs import EnvBase

from phalanx.checkpoint import load_checkpoint
from phalanx.evaluation import env_task, ordered_groups

BUILTIN_OPPONENTS = ("self", "random", "scripted")


def _algos() -> dict[str, type]:
    from phalanx.losses import ALGOS

    return ALGOS


def _check_supported(algo, env: EnvBase, name: str) -> None:
    if not algo.supports_env(env):
        raise ValueError(
            f"algo={name} does not support this env (groups {list(env.group_map)}); "
            "pick another algo or env."
        )


def build_frozen(run_dir: str | Path, *, group: str, device: torch.device, seed: int):
    """The first team of the run in ``run_dir``, as the learner of ``group`` (not trained).

    The learner is built on that run's own env (one sub-env), so its networks have the sizes
    they were trained with; its policy then acts on any env with the same view and features
    (per-agent and shared networks handle other agent counts).
    """
    from phalanx.config import load

    checkpoint = load_checkpoint(run_dir, map_location=device)
    saved = load(Path(run_dir) / "config.yaml")
    source_env = OmegaConf.to_object(saved.env).build(num_envs=1, device=device, seed=seed)
    algo = OmegaConf.to_object(saved.algo)
    learner = algo.build(env=source_env, group=group, device=device, seed=seed)
    first_group = next(iter(checkpoint["learners"]))
    learner.load_state_dict(checkpoint["learners"][first_group])
    return learner


def _opponent(opponent: str, *, env: EnvBase, group: str, device, seed: int):
    """The learner of the second team for a bot or run-directory ``opponent``."""
    if opponent in BUILTIN_OPPONENTS:
        bot = _algos()[opponent]()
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
) -> dict:
    """``group -> GroupLearner`` for every group of ``env`` (module docstring for the rules).

    ``source_env`` (default ``env``) is the env the ``algo`` learners are built on: evaluation
    passes the training env so that networks keep their trained sizes on a larger grid or team.
    Bots are always built on ``env``.
    """
    algo = OmegaConf.to_object(algo_cfg)
    source_env = env if source_env is None else source_env
    _check_supported(algo, source_env, algo_name)
    learners = {}
    for index, group in enumerate(ordered_groups(env)):
        group_seed = seed + 1000 * index
        if env_task(env) == "battle" and index == 1 and opponent != "self":
            learners[group] = _opponent(
                opponent, env=env, group=group, device=device, seed=group_seed
            )
        else:
            learners[group] = algo.build(
                env=source_env, group=group, device=device, seed=group_seed
            )
    return learners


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
    learners: dict, *, explore: bool, greedy: tuple[str, ...] = ()
) -> TensorDictModuleBase:
    """One module running every group's policy in turn (each writes ``(group, "action")``).

    Groups in ``greedy`` act without exploration even when ``explore`` is True (frozen
    opponents).
    """
    return TensorDictSequential(
        *[
            learner.policy(explore=explore and group not in greedy)
            for group, learner in learners.items()
        ]
    )
