"""The training loop of ``phalanx train``: collect, store, optimize, evaluate, log, checkpoint.

Read it top to bottom: :func:`train` -> :func:`setup` (envs, learners, collector) ->
:func:`run_loop` -> :func:`iteration` (one collector batch: :func:`store`, :func:`optimize`,
:func:`episode_metrics`, :func:`evaluate_policy`, log, checkpoint) -> :func:`finish` (final
evaluation, ``episode.gif``, ``curves.png``, ``summary.json``).

One iteration is one collector batch of ``collector.frames_per_batch`` env steps (counted over the
batch of sub-envs, as torchrl counts); by default one full episode per sub-env. The collector
resets the envs at each iteration, so a checkpoint taken between iterations (learners, counters,
RNG states) lets ``resume`` continue to the same metrics as an uninterrupted run.

Logged metrics (``metrics.csv``, one row per iteration; also sent to the torchrl logger):

- ``iteration``, ``frames`` (env steps so far, over the batch);
- ``train/reward`` (mean reward per agent and step of the scored teams), ``train/episodes``,
  ``train/episode_return`` (per agent), ``train/coverage``, ``train/success_rate`` (formation),
  ``train/win_rate``, ``train/alive_ratio`` (battle), at the episode ends of the batch;
- the learners' metrics (``train/td_loss``, ``train/epsilon``...; with several trained groups
  ``train/<group>/td_loss``);
- ``eval/...`` every ``eval.every`` iterations: the fields of :mod:`phalanx.evaluation` (on
  validation episodes with ``eval.select=best``, which keeps the best networks in ``best.pt``);
- ``perf/fps`` (env steps per second of the iteration), ``perf/agent_steps_per_s`` (agent
  transitions per second), ``perf/time_env_collect``, ``perf/time_buffer``,
  ``perf/time_learner``, ``perf/time_eval`` (seconds spent in this iteration),
  ``perf/wall_time_s`` (so far).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import json
import math
import re
import signal
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from torchrl.collectors import Collector
from torchrl.envs import EnvBase
from tqdm import tqdm

from phalanx.algorithms import ALGOS
from phalanx.checkpoint import (
    BEST,
    CHECKPOINT,
    checkpoint_path,
    load_best,
    load_checkpoint,
    rng_state,
    save_checkpoint,
    set_rng_state,
)
from phalanx.collectors import make_collector
from phalanx.config import (
    COMMAND_LINE,
    annotated_yaml,
    eval_env_config,
    eval_num_envs,
    load,
    next_switch,
    phase_config,
    read_sources,
    schema_name,
    to_saved,
    validate,
    value_sources,
)
from phalanx.envs.configs import ENVS
from phalanx.evaluation import (
    SELECTION_ORDER,
    evaluate_run,
    final_metrics,
    run_episodes,
    seeded_evaluation,
)
from phalanx.outputs import MetricsLog, plot_curves
from phalanx.runtime import resolve_device, seed_everything, set_threads
from phalanx.teams import (
    build_teams,
    env_task,
    joint_policy,
    load_learner_state,
    ordered_groups,
    scored_groups,
    sub_env_opponents,
)
from phalanx.tracking import log_outputs, open_logger

#: exit status of a run stopped by Ctrl-C (128 + SIGINT, as shells report it).
EXIT_INTERRUPTED = 130
#: about the most frames kept in ``episode.gif`` (longer episodes are subsampled).
GIF_FRAMES = 200
_RENAMED = {"success": "success_rate", "win": "win_rate"}


@dataclass
class Run:
    """Everything one training run holds."""

    cfg: DictConfig
    env_name: str
    algo_name: str
    run_dir: Path
    env_cfg: Any
    env: EnvBase
    eval_env: EnvBase
    learners: dict
    trained: list[str]
    eval_learners: dict
    collector: Any
    metrics: MetricsLog
    frames_per_batch: int
    opponent: str = "self"
    """The training opponent now (``opponent``, or the ``opponent_schedule`` phase)."""
    iteration: int = 0
    frames: int = 0
    wall_time_s: float = 0.0
    selected: dict[str, Any] | None = None
    """``eval.select=best``: the best periodic evaluation so far (``metric``, ``value``,
    ``iteration``, ``frames``), whose networks are in ``best.pt``."""


def default_run_dir(env_name: str, algo_name: str) -> Path:
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S-%f")
    return Path("runs") / f"{env_name}-{algo_name}" / stamp


def train(
    cfg: DictConfig, run_dir: str | Path | None = None, sources: dict[str, str] | None = None
) -> dict[str, Any]:
    """Train with ``cfg`` (a composed root config, :func:`phalanx.config.compose`) and return
    ``summary.json``'s content. ``sources`` (from :func:`phalanx.config.finalize`) annotate the
    run's ``config.yaml`` with where each value came from.

    With ``cfg.resume`` set, the run in that directory continues with its saved config (pass
    overrides to :func:`resume` to change e.g. ``train.total_frames``).
    """
    if cfg.resume is not None:
        return resume(cfg.resume)
    return run_loop(setup(cfg, run_dir, sources=sources))


def resume(run_dir: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> dict[str, Any]:
    """Continue the run in ``run_dir`` from its checkpoint, its config updated by ``overrides``."""
    checkpoint_path(run_dir)
    cfg = resume_config(run_dir, overrides)
    sources = read_sources(Path(run_dir) / "config.yaml")
    sources.update({o.split("=", 1)[0]: f"{COMMAND_LINE} (resume)" for o in overrides})
    checkpoint = load_checkpoint(run_dir, map_location=resolve_device(cfg.device))
    if not checkpoint.get("replay", True):
        raise ValueError(
            f"run directory {str(run_dir)!r} was saved without its replay memories "
            "(train.final_replay=false), so it cannot be resumed; evaluate it or train anew."
        )
    return run_loop(setup(cfg, Path(run_dir), checkpoint=checkpoint, sources=sources))


def resume_config(run_dir: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> DictConfig:
    """The saved config of ``run_dir`` with ``key=value`` overrides (groups cannot change)."""
    cfg = load(Path(run_dir) / "config.yaml")
    for override in overrides:
        key = override.split("=", 1)[0].lstrip("+")
        if key in ("env", "algo", "experiment") or "=" not in override:
            raise ValueError(
                f"cannot apply {override!r} when resuming: only key=value overrides of single "
                "values (e.g. train.total_frames=40000) can change."
            )
        cfg = OmegaConf.merge(cfg, OmegaConf.from_dotlist([override]))
    cfg.resume = str(run_dir)
    return cfg


def setup(
    cfg: DictConfig,
    run_dir: str | Path | None,
    checkpoint: dict | None = None,
    sources: dict[str, str] | None = None,
) -> Run:
    """Build a run in one pass (restored from ``checkpoint`` if given): check the config and set
    up the process, build the envs, the teams (a learner per group), the collector, then write
    the run directory's ``config.yaml`` (annotated with ``sources``; default: traced from the
    preset) and open its logger."""
    env_name, algo_name, device = prepare(cfg)
    run_dir = Path(run_dir) if run_dir is not None else default_run_dir(env_name, algo_name)
    if checkpoint is None:
        refuse_overwrite(run_dir, cfg.train.overwrite)
    done_frames = checkpoint["frames"] if checkpoint is not None else 0
    env_cfg, env, eval_env = build_envs(cfg, device, done_frames)
    first = first_env(cfg, env, device, done_frames)
    teams = build_teams(
        phase_config(cfg, done_frames),
        env=env,
        eval_env=eval_env,
        algo_name=algo_name,
        device=device,
        frames=done_frames,
        source_env=first,
    )
    if checkpoint is None:
        check_env_schedule(cfg, teams.learners, first)
    frames_per_batch = batch_frames(cfg, env_cfg)
    for learner in teams.learners.values():
        learner.check_batch(frames_per_batch // cfg.collector.num_envs)
    if checkpoint is None and cfg.train.total_frames < frames_per_batch:
        print(
            f"Note: train.total_frames={cfg.train.total_frames} is less than one iteration "
            f"({frames_per_batch} frames: collector.num_envs x the episode length); training "
            "one iteration.",
            file=sys.stderr,
        )
    collector = make_collector(
        env=env,
        policy=joint_policy(
            teams.learners, explore=True, greedy=teams.frozen, assist=cfg.assist, env=env
        ),
        frames_per_batch=frames_per_batch,
        total_frames=max(cfg.train.total_frames - done_frames, frames_per_batch),
        device=device,
        reset_at_each_iter=True,
        workers=worker_envs(cfg, env_cfg, device, done_frames),
        backend=cfg.collector.backend,
        ray_address=cfg.collector.ray_address,
    )
    # after the collector: building it runs the policy once, which must not advance the
    # restored bots' generators (an uninterrupted run ran that step before its first iteration)
    for group, state in (checkpoint or {}).get("learners", {}).items():
        load_learner_state(teams.learners[group], state, group=group)
    if sources is None:
        sources = value_sources(cfg, env_name, algo_name, {})
    saved = to_saved(cfg, env_name=env_name, algo_name=algo_name)
    run_dir.mkdir(parents=True, exist_ok=True)  # once everything is built: no stray directory
    (run_dir / "config.yaml").write_text(annotated_yaml(saved, sources))
    logger = open_logger(
        cfg,
        run_dir=run_dir,
        env_name=env_name,
        algo_name=algo_name,
        state=(checkpoint or {}).get("logger"),
    )
    run = Run(
        cfg=cfg,
        env_name=env_name,
        algo_name=algo_name,
        run_dir=run_dir,
        env_cfg=env_cfg,
        env=env,
        eval_env=eval_env,
        learners=teams.learners,
        trained=teams.trained,
        eval_learners=teams.eval_learners,
        collector=collector,
        metrics=MetricsLog(run_dir / "metrics.csv", logger=logger),
        frames_per_batch=frames_per_batch,
        opponent=teams.opponent,
    )
    if checkpoint is not None:
        _restore(run, checkpoint, logger)
    return run


#: seed stride between collector workers' envs (worker i: ``seed + WORKER_SEEDS * i``).
WORKER_SEEDS = 1000


def worker_envs(cfg: DictConfig, env_cfg: Any, device: torch.device, frames: int) -> list:
    """With ``collector.num_workers > 1``, one env factory per worker, each with its share of
    the sub-envs; a resumed run (``frames`` done) seeds them anew from its frame count."""
    workers = cfg.collector.num_workers
    if workers == 1 and cfg.collector.backend == "local":
        return []
    share = cfg.collector.num_envs // workers
    return [
        functools.partial(
            env_cfg.build, num_envs=share, device=device, seed=cfg.seed + WORKER_SEEDS * i + frames
        )
        for i in range(workers)
    ]


def refuse_overwrite(run_dir: Path, overwrite: bool) -> None:
    """A new run never writes over another run's checkpoint or summary unless asked to."""
    taken = [name for name in (CHECKPOINT, "summary.json") if (run_dir / name).exists()]
    if taken and not overwrite:
        raise ValueError(
            f"run directory {str(run_dir)!r} already holds a run ({taken[0]}); continue it with "
            f"resume={run_dir}, pick another hydra.run.dir, or pass train.overwrite=true."
        )


def prepare(cfg: DictConfig) -> tuple[str, str, torch.device]:
    """Check ``cfg``, set this process's threads and seeds; the env's and the algorithm's
    names and the device."""
    validate(cfg)
    set_threads(cfg.threads)
    device = resolve_device(cfg.device)
    seed_everything(cfg.seed)
    return schema_name(cfg.env, ENVS), schema_name(cfg.algo, ALGOS), device


def build_envs(
    cfg: DictConfig, device: torch.device, frames: int = 0
) -> tuple[Any, EnvBase, EnvBase]:
    """The env config, the training env (``collector.num_envs`` sub-envs) and the evaluation
    env (``eval.env`` changes applied; an external env's copies in this process even with
    ``env.parallel``, so it renders), seeded from ``seed``. With an ``env_schedule`` the
    training env is the one of the phase reached after ``frames`` frames and the evaluation
    env the last phase's."""
    env_cfg = OmegaConf.to_object(phase_config(cfg, frames).env)
    env = env_cfg.build(num_envs=cfg.collector.num_envs, device=device, seed=cfg.seed)
    eval_cfg = eval_env_config(cfg)
    if getattr(eval_cfg, "parallel", False):
        # worker processes speed up collection; the evaluation renders its GIF from its copies
        eval_cfg = dataclasses.replace(eval_cfg, parallel=False)
    eval_env = eval_cfg.build(
        num_envs=eval_num_envs(cfg), device=device, seed=cfg.seed + cfg.eval.seed_offset
    )
    return env_cfg, env, eval_env


def first_env(cfg: DictConfig, env: EnvBase, device: torch.device, frames: int) -> EnvBase:
    """The env the learners are built on: the one before the first ``env_schedule`` phase
    (``env`` itself until then), so their networks keep one size through the curriculum."""
    if not cfg.env_schedule or frames < cfg.env_schedule[0].from_frames:
        return env
    return OmegaConf.to_object(cfg.env).build(num_envs=1, device=device, seed=cfg.seed)


def batch_frames(cfg: DictConfig, env_cfg: Any) -> int:
    """Frames of one collector batch: ``collector.frames_per_batch``, or one episode of every
    sub-env of the env ``env_cfg`` (a built env config) when it is null."""
    return cfg.collector.frames_per_batch or cfg.collector.num_envs * env_cfg.episode_limit


def check_env_schedule(cfg: DictConfig, learners: dict, first: EnvBase) -> None:
    """Build every ``env_schedule`` phase's env once before training starts, so an impossible
    phase (sizes, layout) is refused now, not when the run reaches it, and refuse a phase that
    changes the team size of a learner whose memory holds whole-team transitions of one size."""
    fixed = [group for group, learner in learners.items() if getattr(learner, "team_memory", 0)]
    sizes = {group: len(first.group_map[group]) for group in fixed}
    for index, phase in enumerate(cfg.env_schedule):
        phased = OmegaConf.to_object(phase_config(cfg, phase.from_frames).env)
        try:
            built = phased.build(num_envs=1, device=first.device, seed=cfg.seed)
        except ValueError as error:
            raise ValueError(f"env_schedule[{index}]: {error}") from None
        changed = {group: len(built.group_map[group]) for group in fixed}
        if changed != sizes:
            raise ValueError(
                f"env_schedule[{index}] changes the team size ({sizes} -> {changed}), and the "
                f"memory of algo={schema_name(cfg.algo, ALGOS)} holds whole-team transitions of "
                "one size; keep the team (env.n_agents) or use a learner of agent transitions "
                "(the DQN family's shared or per-agent networks, mapf_dqn)."
            )


def _restore(run: Run, checkpoint: dict, logger) -> None:
    run.iteration = checkpoint["iteration"]
    run.frames = checkpoint["frames"]
    run.wall_time_s = checkpoint["wall_time_s"]
    run.selected = checkpoint.get("selected")
    run.metrics = MetricsLog.resume(
        run.run_dir / "metrics.csv", iterations=run.iteration, logger=logger
    )
    set_rng_state(checkpoint["rng"], {"train": run.env, "eval": run.eval_env})


def run_loop(run: Run) -> dict[str, Any]:
    """Iterate the collector until the frame budget (or ``train.stop_after_iterations``).

    When no group trains (``random``, ``greedy``, ``scripted`` against a bot), there is nothing
    to collect for: the run goes straight to its final evaluation (``frames`` = 0). At each
    ``opponent_schedule`` switch the run checkpoints and is rebuilt from that checkpoint with
    the next opponent (:func:`switch_opponent`), exactly as ``resume`` would.
    """
    try:
        return _run_loop(run)
    except OSError as error:
        # a write failed (a full disk): the files written so far stay as they are, the
        # logger's buffered rows are not flushed into a half-written file at exit, and the
        # error carries the run directory, for the resume= command it is reported with
        with contextlib.suppress(OSError):
            close_logger(run)
        error.run_dir = run.run_dir
        raise


def _run_loop(run: Run) -> dict[str, Any]:
    cfg = run.cfg
    if not run.trained:
        run.collector.shutdown()
        return finish(run)
    progress = tqdm(
        total=cfg.train.total_frames,
        initial=run.frames,
        unit="frame",
        unit_scale=True,
        disable=not cfg.train.progress,
        desc=f"{run.env_name}/{run.algo_name}",
    )
    try:
        with interrupt_at_iteration_end() as interrupted:
            while collect_phase(run, progress, interrupted):
                run = switch_opponent(run)
    finally:
        progress.close()
        run.collector.shutdown()
    if interrupted.is_set():
        checkpoint(run)
        close_logger(run)
        print(
            f"Interrupted at iteration {run.iteration} ({run.frames} frames), checkpoint saved; "
            f"continue with: phalanx train resume={run.run_dir}",
            file=sys.stderr,
        )
        raise SystemExit(EXIT_INTERRUPTED)
    stop_after = cfg.train.stop_after_iterations
    if (
        stop_after is not None
        and run.iteration >= stop_after
        and run.frames < cfg.train.total_frames
    ):
        checkpoint(run)
        close_logger(run)
        return {"stopped_at_iteration": run.iteration, "frames": run.frames}
    return finish(run)


@contextlib.contextmanager
def interrupt_at_iteration_end() -> Iterator[threading.Event]:
    """While inside, a first Ctrl-C (SIGINT) sets the yielded event instead of raising, so the
    loop ends at the next iteration boundary and checkpoints; a second one raises as usual."""
    interrupted = threading.Event()

    def on_sigint(signum, frame) -> None:
        if interrupted.is_set():
            raise KeyboardInterrupt
        interrupted.set()

    try:
        previous = signal.signal(signal.SIGINT, on_sigint)
    except ValueError:  # not the main thread: no handler, Ctrl-C raises as usual
        yield interrupted
        return
    try:
        yield interrupted
    finally:
        signal.signal(signal.SIGINT, previous)


def collect_phase(run: Run, progress: tqdm, interrupted: threading.Event) -> bool:
    """Iterations with the current opponent; True when they stopped at an opponent switch."""
    cfg = run.cfg
    stop_after = cfg.train.stop_after_iterations
    switch = next_switch(cfg, run.frames)
    batches = iter(run.collector)
    while run.frames < cfg.train.total_frames and (
        stop_after is None or run.iteration < stop_after
    ):
        if interrupted.is_set():
            return False
        if switch is not None and run.frames >= switch:
            return True
        start = time.perf_counter()
        batch = next(batches, None)
        if batch is None:
            break
        row = iteration(run, batch, collect_time=time.perf_counter() - start)
        progress.update(batch.numel())
        progress.set_postfix(fps=f"{row['perf/fps']:.0f}", refresh=False)
    return False


def close_logger(run: Run) -> None:
    """Flush and close the run's torchrl logger (a resume or an opponent switch reopens it)."""
    if run.metrics.logger is not None:
        run.metrics.logger.shutdown()


def switch_opponent(run: Run) -> Run:
    """Checkpoint ``run`` and rebuild it from that checkpoint (the next opponent's phase)."""
    checkpoint(run)
    run.collector.shutdown()
    close_logger(run)
    device = resolve_device(run.cfg.device)
    saved = load_checkpoint(run.run_dir, map_location=device)
    sources = read_sources(run.run_dir / "config.yaml")
    switched = setup(run.cfg, run.run_dir, checkpoint=saved, sources=sources)
    print(f"Opponent: {run.opponent} -> {switched.opponent} at {switched.frames} frames")
    return switched


def iteration(run: Run, batch: TensorDictBase, *, collect_time: float) -> dict[str, float]:
    """One batch: store it, optimize, evaluate when due, log one row, checkpoint when due."""
    run.iteration += 1
    run.frames += batch.numel()
    times = {"env_collect": collect_time}
    start = time.perf_counter()
    store(run, batch)
    times["buffer"] = time.perf_counter() - start
    start = time.perf_counter()
    row: dict[str, float] = {"iteration": run.iteration, "frames": run.frames}
    row.update(optimize(run))
    if not isinstance(run.collector, Collector):
        run.collector.update_policy_weights_()  # the workers' copies act with the new networks
    if run.cfg.train.clear_memory_each_episode and bool(batch.get(("next", "done")).any()):
        clear_memories(run)
    times["learner"] = time.perf_counter() - start
    start = time.perf_counter()
    row.update(episode_metrics(batch, run.env))
    check_finite(run, row)
    every = run.cfg.eval.every
    if every and run.iteration % every == 0:
        selecting = run.cfg.eval.select == "best"
        scores = evaluate_policy(run, run.cfg.eval.episodes, validation=selecting)[0]
        row.update(scores)
        if selecting:
            keep_best(run, scores)
    times["eval"] = time.perf_counter() - start
    row.update(perf_metrics(run, batch.numel(), times))
    run.metrics.append(row)
    if run.iteration % run.cfg.train.checkpoint_every == 0:
        checkpoint(run)
    return row


class TrainingDiverged(ValueError):
    """A loss, gradient or reward went NaN or infinite; the last good checkpoint is kept."""


def check_finite(run: Run, row: dict[str, float]) -> None:
    """Stop with one sentence when a ``train/`` metric of this iteration is NaN or infinite
    (before it is logged or checkpointed, so ``checkpoint.pt`` stays the last good one)."""
    bad = [name for name, value in row.items() if name.startswith("train/")]
    bad = [name for name in bad if not math.isfinite(row[name])]
    if bad:
        raise TrainingDiverged(
            f"training went non-finite at iteration {run.iteration} ({run.frames} frames): "
            f"{', '.join(bad)}; the last good checkpoint is in {run.run_dir} (lower algo.lr, "
            "or check the reward terms)"
        )


def store(run: Run, batch: TensorDictBase) -> None:
    """Every trained learner takes the batch into its replay memory."""
    for group in run.trained:
        run.learners[group].extend(batch)


def optimize(run: Run) -> dict[str, float]:
    """``learner.update`` of every trained group (names ``train/<group>/...`` when several)."""
    metrics: dict[str, float] = {}
    for group in run.trained:
        for name, value in run.learners[group].update(run.frames).items():
            if len(run.trained) > 1:
                name = name.replace("train/", f"train/{group}/", 1)
            metrics[name] = float(value)
    return metrics


def clear_memories(run: Run) -> None:
    """Empty the replay memories (thesis Algorithm 1: at each episode end)."""
    for group in run.trained:
        learner = run.learners[group]
        if not hasattr(learner, "clear_memory"):
            raise ValueError(
                f"train.clear_memory_each_episode=true but algo={run.algo_name} "
                "has no memory to clear."
            )
        learner.clear_memory()


def episode_metrics(batch: TensorDictBase, env: EnvBase) -> dict[str, float]:
    """``train/...`` metrics of a ``[B, T]`` batch: reward, and the episodes that ended in it."""
    groups = scored_groups(env)
    n_agents = sum(len(env.group_map[group]) for group in groups)
    nxt = batch.get("next")
    steps, length = batch.batch_size[0], batch.batch_size[1]
    reward = sum(nxt.get((g, "reward")).reshape(steps, length, -1).sum(-1) for g in groups)
    done = nxt.get("done").reshape(steps, length)
    row = {"train/reward": float(reward.sum()) / (reward.numel() * n_agents)}
    running = torch.zeros(steps, device=reward.device)
    returns = []
    for t in range(length):
        running = running + reward[:, t]
        returns.append(running[done[:, t]])
        running = torch.where(done[:, t], torch.zeros_like(running), running)
    ended = torch.cat(returns)
    row["train/episodes"] = float(ended.numel())
    if ended.numel():
        row["train/episode_return"] = float(ended.mean()) / n_agents
        for name, value in final_metrics(env_task(env), nxt[done], ordered_groups(env)).items():
            row[f"train/{_RENAMED.get(name, name)}"] = float(value.float().mean())
    return row


def evaluate_policy(
    run: Run,
    episodes: int,
    *,
    record_frames: bool = False,
    per_step: bool = False,
    validation: bool = False,
) -> tuple[dict[str, Any], list]:
    """Deterministic episodes on the evaluation env; the env, the global RNG and the bots are
    reseeded (:func:`~phalanx.evaluation.seeded_evaluation`) so every evaluation is alike:
    from ``seed + eval.seed_offset``, or ``eval.validation_seed_offset`` with ``validation``.

    Returns the ``eval/...`` metrics (with ``per_step``, also the per-step curve lists of
    :func:`~phalanx.evaluation.run_episodes`) and the frames of one episode (when
    ``record_frames``).
    """
    cfg = run.cfg
    limit = eval_env_config(cfg).episode_limit
    offset = cfg.eval.validation_seed_offset if validation else cfg.eval.seed_offset
    seed = cfg.seed + offset
    run.eval_env.set_seed(seed)
    with seeded_evaluation(run.eval_learners, seed, run.eval_env.device):
        fields, frames = run_episodes(
            run.eval_env,
            joint_policy(run.eval_learners, explore=False, assist=cfg.assist, env=run.eval_env),
            episodes,
            record_frames,
            max_steps=limit,
            frame_every=max(1, math.ceil(limit / GIF_FRAMES)),
            per_step=per_step,
            opponents=sub_env_opponents(run.eval_learners, run.eval_env.batch_size[0]),
        )
    return {f"eval/{name}": value for name, value in fields.items() if name != "episodes"}, frames


def keep_best(run: Run, scores: dict[str, Any]) -> None:
    """``eval.select=best``: when this periodic evaluation scores at least as high as the best
    so far, write the trained groups' states (without replay) to ``best.pt``. With
    ``eval.select_by=worst`` the score is the lowest of the per-opponent ones
    (``worst_<metric>``)."""
    metric = next(name for name in SELECTION_ORDER if f"eval/{name}" in scores)
    value = float(scores[f"eval/{metric}"])
    if run.cfg.eval.select_by == "worst":
        value = min(float(v) for k, v in scores.items() if k.startswith(f"eval/{metric}_vs_"))
        metric = f"worst_{metric}"
    if run.selected is not None and value < run.selected["value"]:
        return
    run.selected = {
        "metric": metric,
        "value": value,
        "iteration": run.iteration,
        "frames": run.frames,
    }
    states = {group: run.learners[group].state_dict(replay=False) for group in run.trained}
    save_checkpoint(run.run_dir / BEST, {"learners": states, **run.selected})


def perf_metrics(run: Run, frames: int, times: dict[str, float]) -> dict[str, float]:
    total = sum(times.values())
    run.wall_time_s += total
    agents = sum(len(agents) for agents in run.env.group_map.values())
    fps = frames / max(total, 1e-9)
    row = {"perf/fps": fps, "perf/agent_steps_per_s": fps * agents}
    row.update({f"perf/time_{name}": value for name, value in times.items()})
    row["perf/wall_time_s"] = run.wall_time_s
    return row


def checkpoint(run: Run, *, replay: bool = True) -> Path:
    """Write ``checkpoint.pt`` (see :mod:`phalanx.checkpoint`); ``replay=False`` leaves the
    replay memories out (``train.final_replay``)."""
    saved = to_saved(run.cfg, env_name=run.env_name, algo_name=run.algo_name)
    learners = {group: learner.state_dict(replay) for group, learner in run.learners.items()}
    payload = {
        "config": OmegaConf.to_container(saved),
        "learners": learners,
        "replay": replay,
        "iteration": run.iteration,
        "frames": run.frames,
        "wall_time_s": run.wall_time_s,
        "rng": rng_state({"train": run.env, "eval": run.eval_env}),
        "selected": run.selected,
    }
    if run.metrics.logger is not None:
        payload["logger"] = run.metrics.logger.state_dict()
    return save_checkpoint(run.run_dir / CHECKPOINT, payload)


def finish(run: Run) -> dict[str, Any]:
    """Final evaluation and ``summary.json`` first, then the optional outputs (``episode.gif``,
    ``curves.png``, the zero-shot shapes, which update the summary); prints the paths. With
    ``eval.select=best`` all of them use the networks of ``best.pt`` (``summary["selected"]``
    says which evaluation chose them); ``checkpoint.pt`` keeps the last ones."""
    cfg = run.cfg
    checkpoint(run, replay=cfg.train.final_replay)
    selected = cfg.eval.select == "best" and run.selected is not None
    best = load_best(run.run_dir, resolve_device(cfg.device)) if selected else None
    for group, state in (best or {}).get("learners", {}).items():
        load_learner_state(run.learners[group], state, group=group)
    metrics, frames = evaluate_policy(
        run, cfg.eval.final_episodes, record_frames=cfg.eval.gif, per_step=True
    )
    summary = {
        "env": run.env_name,
        "algo": run.algo_name,
        "assist": cfg.assist,
        "seed": cfg.seed,
        "opponent": cfg.opponent,
        **({"opponent_schedule": _schedule(cfg)} if cfg.opponent_schedule else {}),
        "frames": run.frames,
        "iterations": run.iteration,
        "wall_time_s": run.wall_time_s,
        **({"selected": run.selected} if best else {}),
        "eval": {name.removeprefix("eval/"): value for name, value in metrics.items()},
    }
    summary_path = run.run_dir / "summary.json"
    summary_path.write_text(json.dumps(summary, indent=2) + "\n")
    outputs = {}
    if cfg.eval.gif and frames:
        from phalanx.envs.render import save_gif

        outputs["GIF"] = run.run_dir / "episode.gif"
        save_gif(frames, outputs["GIF"], fps=cfg.eval.gif_fps)
    outputs["Curves"] = plot_curves(
        run.metrics.rows,
        run.run_dir / "curves.png",
        title=f"{run.env_name} / {method_name(cfg, run.algo_name)}",
    )
    if cfg.eval.zero_shot:
        summary["zero_shot"] = zero_shot(run)
        summary_path.write_text(json.dumps(summary, indent=2) + "\n")
    outputs["Summary"] = summary_path
    log_outputs(run.metrics.logger, run.run_dir, summary)
    print(f"{'Method:':9s}{method_name(cfg, run.algo_name)}, {run.env_name}, seed {cfg.seed}")
    for label, path in outputs.items():
        print(f"{label + ':':9s}{Path(path)}")
    return summary


def method_name(cfg: DictConfig, algo_name: str) -> str:
    """The algorithm with the assist it ran with (``mapf_dqn + search assist``)."""
    return algo_name if cfg.assist == "none" else f"{algo_name} + {cfg.assist} assist"


def _schedule(cfg: DictConfig) -> list[dict[str, Any]]:
    return [dict(OmegaConf.to_container(phase)) for phase in cfg.opponent_schedule]


def zero_shot_tag(shape: str) -> str:
    """The ``phalanx evaluate`` tag of a zero-shot shape (``spiral:2`` -> ``spiral_2``)."""
    return re.sub(r"[^A-Za-z0-9_-]", "_", shape)


def zero_shot(run: Run) -> dict[str, dict[str, float]]:
    """``phalanx evaluate`` of the finished run on every ``eval.zero_shot`` shape (tagged
    ``eval_<shape>.json``); returns ``{shape: {coverage, success_rate, return, steps}}``."""
    cfg = run.cfg
    changes = [
        f"env.{key}={'null' if value is None else value}"
        for key, value in cfg.eval.zero_shot_env.items()
    ]
    results = {}
    for shape in tqdm(cfg.eval.zero_shot, desc="zero-shot", disable=not cfg.train.progress):
        fields = evaluate_run(
            run.run_dir,
            [
                *changes,
                f"env.shape={shape}",
                f"episodes={cfg.eval.zero_shot_episodes}",
                f"tag={zero_shot_tag(shape)}",
            ],
        )
        results[shape] = {
            name: fields[name] for name in ("coverage", "success_rate", "return", "steps")
        }
    return results
