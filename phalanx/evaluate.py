"""``phalanx evaluate <run_dir> [overrides]``: deterministic episodes of a trained run.

The checkpoint's learners are rebuilt on the run's own training env (so the networks keep their
trained sizes) and their greedy policies act on the evaluation env, which overrides may change:
``env.height=40 env.width=40 env.shape=x env.n_agents=120 env.max_steps=200`` evaluates
zero-shot on a larger grid, another shape and more agents (per-agent networks: agent ``i`` uses
network ``i mod n_trained``; shared networks: the same network for all; joint networks need the
trained agent count).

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
``alive_by_step``, see :mod:`phalanx.evaluation`; figures 5.9-5.10), which
``phalanx report`` draws as ``report_steps.png``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from phalanx.checkpoint import checkpoint_path, load_checkpoint
from phalanx.config import eval_num_envs, load, validate
from phalanx.evaluation import env_task, run_episodes, seeded_evaluation
from phalanx.teams import SELF_PLAY, build_learners, joint_policy

OPTIONS = ("episodes", "opponent", "gif", "tag", "heatmap")


def evaluation_config(
    run_dir: str | Path, overrides: list[str] | tuple[str, ...] = ()
) -> tuple[DictConfig, dict[str, Any]]:
    """The run's saved config with ``overrides`` applied, and the evaluate-only options.

    The starting env is the run's evaluation env (``env`` with the ``eval.env`` changes);
    ``env.*`` overrides apply on top of it."""
    cfg = load(Path(run_dir) / "config.yaml")
    cfg.env = OmegaConf.merge(cfg.env, cfg.eval.env)
    cfg.eval.env = {}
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
        learners[group].load_state_dict(state)


def evaluate_run(run_dir: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> dict:
    """Evaluate the run in ``run_dir``; writes ``<run_dir>/<stem>.json`` (and the gif and visit
    maps when asked, see the module docstring) and returns the JSON's fields."""
    from phalanx.train import resolve_device, seed_everything

    run_dir = Path(run_dir)
    checkpoint_path(run_dir)
    cfg, options = evaluation_config(run_dir, overrides)
    device = resolve_device(cfg.device)
    checkpoint = load_checkpoint(run_dir, map_location=device)
    seed_everything(cfg.seed)
    saved = load(run_dir / "config.yaml")
    env_cfg = OmegaConf.to_object(cfg.env)
    env = env_cfg.build(
        num_envs=eval_num_envs(cfg),
        device=device,
        seed=cfg.seed + cfg.eval.seed_offset,
    )
    source_env = OmegaConf.to_object(saved.env).build(num_envs=1, device=device, seed=cfg.seed)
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
