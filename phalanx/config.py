"""The root configuration of a Phalanx run, and the one loop that registers every schema.

Structure (Hydra groups in ``configs/``; each YAML file holds values only)::

    env:        an entry of phalanx.envs.configs.ENVS       (configs/env/<name>.yaml)
    algo:       an entry of phalanx.algorithms.ALGOS        (configs/algo/<name>.yaml)
    collector:  CollectionConfig  sub-envs and steps per iteration (torchrl Collector)
    train:      TrainConfig       budget, checkpoints, memory clearing
    eval:       EvalConfig        deterministic evaluation
    logger:     LoggerConfig      csv / tensorboard / wandb / mlflow
    assist:     none | explore | explore_unreachable | search   (hand-written help, off by default)
    seed, device, resume, opponent, opponent_mix, opponent_schedule, threads

A value comes from one of three places, later ones winning: the schema (the dataclasses'
defaults, which the group YAML files restate), the ``experiment=<name>`` preset
(``configs/experiment/<name>.yaml``: values for every run, then its ``sections``, each for
the envs and algorithms its ``when`` names, applied in order), and the command line.
:func:`finalize` applies the sections and then the command line again (so the command line
wins over a section), and :func:`value_sources` says where each non-default value came from:
the run's ``config.yaml`` and ``phalanx train --cfg job`` carry it as a comment per line.

Every schema is stored in Hydra's ConfigStore by :func:`register_configs`, so an override with a
typo (``env.heigth=3``) or a wrong type (``env.height=abc``) is an error, not a silent default.

Python use::

    from phalanx.config import compose
    cfg = compose(["env=battle", "algo=ddqn", "train.total_frames=2000"])
"""

from __future__ import annotations

import copy
import importlib.util
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf

CONFIG_MODULE = "phalanx.configs"
CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs"


@dataclass
class CollectionConfig:
    """How experience is gathered: one torchrl collector (``phalanx.collectors.make_collector``)
    over a batched env, reset at each iteration (clean boundaries for exact resume), or with
    ``num_workers > 1`` torchrl's ``MultiSyncCollector``. Replay memories belong to each
    learner: ``algo.buffer``."""

    num_envs: int = 8
    """Sub-environments stepped together (the env's batch size B), over all workers."""
    frames_per_batch: int | None = None
    """Env steps (counted over the batch: B per step) per iteration; ``None`` = one full episode
    per sub-env (``num_envs * max_steps``)."""
    num_workers: int = 1
    """Collector processes: ``1`` steps the env in this process; ``N > 1`` gives each of N
    worker processes ``num_envs / N`` sub-envs (seeded ``seed + 1000 * i``) and a copy of the
    policy, synchronised after every optimisation (torchrl ``MultiSyncCollector``). A resumed
    run then continues from fresh worker envs (not bit-exact), and bots' random streams are
    per worker."""
    backend: str = "local"
    """Where the ``num_workers`` collectors run: ``local`` (processes of this machine) or
    ``ray`` (Ray tasks, torchrl ``RayCollector``; needs ``pip install -e ".[ray]"``)."""
    ray_address: str | None = None
    """With ``backend=ray``: the running cluster to use (``auto``: this node's, or
    ``ray://<head>:10001``); ``null`` starts a Ray instance on this machine for the run."""


@dataclass
class TrainConfig:
    """Training budget, checkpoints and the thesis's memory option."""

    total_frames: int = 20_000
    """Env steps to collect in all (counted over the batch, as torchrl collectors count)."""
    checkpoint_every: int = 10
    """Write ``checkpoint.pt`` every this many iterations (and always at the end)."""
    stop_after_iterations: int | None = None
    """End this invocation after this many iterations in all, checkpoint written (split a long job
    into chunks; ``resume=<run_dir>`` continues it exactly)."""
    clear_memory_each_episode: bool = False
    """Empty every replay memory at each episode end (thesis Algorithm 1, line 35)."""
    final_replay: bool = True
    """Keep the replay memories in the final ``checkpoint.pt``. ``false`` drops them once
    training ends (they are most of the file: 0.3-4 GB for a quick run); the run can still be
    evaluated and serve as an opponent, but not resumed."""
    progress: bool = True
    """Show a tqdm progress bar with frames/s."""
    overwrite: bool = False
    """Let a new run write into a directory that holds another run's checkpoint or summary
    (by default that stops with one sentence: ``resume=`` continues a run)."""


@dataclass
class EvalConfig:
    """Deterministic evaluation (greedy actions) on a separate env."""

    every: int = 5
    """Evaluate every this many iterations (0 = only at the end)."""
    episodes: int = 8
    """Episodes per periodic evaluation."""
    final_episodes: int = 16
    """Episodes of the final evaluation written to ``summary.json``."""
    num_envs: int | None = None
    """Sub-envs of the evaluation env (episodes are played in rounds of this many); ``None`` =
    as many as ``episodes``, at most 32."""
    gif: bool = True
    """Write ``episode.gif`` of one deterministic episode at the end."""
    gif_fps: int = 8
    """Frames per second of the GIF."""
    seed_offset: int = 10_000
    """The evaluation env is seeded with ``seed + seed_offset`` before each evaluation, so every
    evaluation of a run sees the same episodes."""
    opponent: str | None = None
    """Two-team envs: the second team during evaluation (``random``, ``scripted``,
    ``scripted+random``: each bot in half the sub-envs, or a run directory); ``None`` = the
    training opponent. With self-play, a fixed yardstick."""
    env: dict[str, Any] = field(default_factory=dict)
    """Env fields changed for the evaluation env only: zero-shot evaluation on another grid,
    shape or team size, e.g. ``{height: 40, width: 40, shape: x, n_agents: 120}``."""
    zero_shot: list[str] = field(default_factory=list)
    """Shapes evaluated zero-shot at the end of training, one ``phalanx evaluate <run>
    env.shape=<shape> tag=<shape>`` each (``eval_<shape>.json``, a column of ``phalanx
    report``), on the evaluation env with the ``zero_shot_env`` changes."""
    zero_shot_env: dict[str, Any] = field(default_factory=dict)
    """Env fields of the zero-shot evaluations, e.g. ``{height: 40, width: 40, n_agents: null,
    n_landmarks: null, max_steps: 200}`` (a larger grid, one agent per landmark)."""
    zero_shot_episodes: int = 4
    """Episodes per zero-shot shape."""
    select: str = "last"
    """The networks a finished run is judged by: ``last`` (those of the last iteration) or
    ``best`` (those of the periodic evaluation that scored highest, ``best.pt``). With ``best``
    the periodic evaluations play validation episodes (``seed + validation_seed_offset``), never
    the final evaluation's; the score is the first of coverage, success rate, win rate and
    return that the task reports; ties go to the later evaluation."""
    select_by: str = "pooled"
    """How ``select=best`` scores an evaluation against ``eval.opponent=scripted+random``:
    ``pooled`` (the score over all its episodes) or ``worst`` (the lower of the two bots'
    scores, so a team that beats one bot and loses to the other is not chosen)."""
    validation_seed_offset: int = 20_000
    """The periodic evaluations' seed offset when ``select=best``."""


@dataclass
class LoggerConfig:
    """Where metrics go besides ``metrics.csv`` (always written)."""

    backend: str = "csv"
    """torchrl logger: ``csv``, ``tensorboard``, ``wandb``, ``mlflow`` or ``none``."""
    project: str = "phalanx"
    """Project / experiment name for wandb and mlflow."""
    run_name: str | None = None
    """The run's name in the tracker; default ``<env>-<algo>-s<seed>``."""
    group: str | None = None
    """The group of runs it belongs to (W&B group, MLflow tag ``group``); default: a ``-m``
    sweep's directory, none for a single run."""
    uri: str | None = None
    """MLflow tracking store; default ``$MLFLOW_TRACKING_URI``, else ``sqlite:///mlflow.db`` in
    the current directory."""


LOGGER_BACKENDS = ("csv", "tensorboard", "wandb", "mlflow", "none")
DEVICES = ("auto", "cpu", "cuda")
#: ``eval.select``: which networks a finished run is judged by.
SELECTIONS = ("last", "best")
#: ``eval.select_by``: the score of a periodic evaluation against a mix of bots.
SELECT_SCORES = ("pooled", "worst")
#: opponents of bots only, which split the sub-envs between them in consecutive blocks.
BOT_MIXES = {"scripted+random": ("scripted", "random")}


@dataclass
class OpponentPhase:
    """One step of a training-opponent curriculum (``opponent_schedule``)."""

    from_frames: int = MISSING
    """From this many frames on (counted as ``train.total_frames``), the second team is..."""
    opponent: str = MISSING
    """...this training opponent (any value of ``opponent``)."""
    opponent_mix: float = 0.5
    """The bots' share of the sub-envs when ``opponent`` mixes self-play with bots
    (``self+scripted``, ``self+random``, ``self+scripted+random``)."""


#: the env keys an ``env_schedule`` phase may set: the grid, the pattern, the team and the
#: episode length (not what an agent sees: its views keep their shape).
SCHEDULED_ENV_KEYS = (
    "height",
    "width",
    "shape",
    "n_agents",
    "n_landmarks",
    "max_steps",
    "obstacle_density",
)


@dataclass
class EnvPhase:
    """One step of a curriculum of env sizes (``env_schedule``)."""

    from_frames: int = MISSING
    """From this many frames on (counted as ``train.total_frames``) the training env is..."""
    env: dict[str, Any] = field(default_factory=dict)
    """...``env`` with these keys changed (any of :data:`SCHEDULED_ENV_KEYS`), on top of the
    earlier phases' changes."""
    updates_per_batch: int | None = None
    """``algo.updates_per_batch`` from then on (a larger team collects more agent transitions
    per batch: more updates keep the replay ratio); ``None`` keeps the previous value."""


#: keys of a section's ``when`` (each a name or a list of names; all given must match).
WHEN_KEYS = ("env", "algo", "family")


@dataclass
class PresetSection:
    """A part of an experiment preset for some envs and algorithms only."""

    when: dict[str, Any] = field(default_factory=dict)
    """Where it applies: ``env`` (env names), ``algo`` (algorithm names) and ``family`` (an
    algorithm name: that one and every algorithm whose config derives from it, so ``family: dqn``
    is the whole DQN family); each a name or a list; all keys given must match."""
    values: dict[str, Any] = field(default_factory=dict)
    """What it sets, keyed from the root like the preset's own values (``algo: {lr: 0.001}``)."""


@dataclass
class PhalanxConfig:
    """Root config of ``phalanx train``."""

    env: Any = MISSING
    """Environment (Hydra group ``env``)."""
    algo: Any = MISSING
    """Learner of every learning group (Hydra group ``algo``)."""
    collector: CollectionConfig = field(default_factory=CollectionConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    seed: int = 0
    """Seed of torch, the training env and (plus ``eval.seed_offset``) the evaluation env."""
    device: str = "auto"
    """``cpu``, ``cuda`` or ``auto`` (cuda when available)."""
    resume: str | None = None
    """Run directory to continue from its ``checkpoint.pt`` (same metrics as an uninterrupted
    run on CPU with a fixed seed)."""
    opponent: str = "self"
    """Two-team envs: the second team is ``self`` (its own learner, self-play), ``random``,
    ``scripted`` (the hand-written bot), ``self+scripted``, ``self+random`` or
    ``self+scripted+random`` (those bots in a share ``opponent_mix`` of the training sub-envs,
    split between them, self-play in the rest), ``scripted+random`` (each bot in half the
    sub-envs) or a run directory (its trained team, frozen)."""
    opponent_mix: float = 0.5
    """Mixed opponents (``self+scripted`` ...): the share of the training sub-envs (the first
    ``ceil(opponent_mix * collector.num_envs)``) where the bots play the second team."""
    opponent_schedule: list[OpponentPhase] = field(default_factory=list)
    """Two-team envs: a curriculum of training opponents. ``opponent`` (with ``opponent_mix``)
    plays until the first phase's ``from_frames``, then each phase's opponent in turn (e.g.
    self-play, then ``self+scripted``: ``[{from_frames: 80000, opponent: self+scripted}]``).
    At a switch the run checkpoints and continues as ``resume`` does, so one command gives
    the same run as stopping and resuming with the new opponent."""
    env_schedule: list[EnvPhase] = field(default_factory=list)
    """Formation envs: a curriculum of env sizes. ``env`` trains until the first phase's
    ``from_frames``, then each phase's changes apply in turn (e.g. 40x40, then
    ``[{from_frames: 400000, env: {height: 80, width: 80, n_landmarks: 200}}]``); the
    networks keep the sizes they were built with for the first env (per-agent networks serve
    a larger team as ``algo.extra_agents`` says), and the evaluations (and ``phalanx
    evaluate``) play the last phase's env. At a switch the run checkpoints and continues as
    ``resume`` does. Learners whose memory holds team transitions (``centralized``,
    ``ctdt``, joint DQN, ``maddpg``) cannot change the team size."""
    threads: int | None = None
    """torch threads of this process; ``None`` = 1 inside a multirun (jobs may run side by side),
    else torch's default."""
    assist: str = "none"
    """Hand-written help for every group's policy, in training and evaluation alike (formation
    envs; :mod:`phalanx.modules.assist`): ``none`` (the policy alone), ``explore`` (agents that
    neither stand on nor see a free landmark take the exploring walk), ``explore_unreachable``
    (also those whose visible landmarks no path inside the view reaches) or ``search`` (those
    first walk a planned path through their memory of the episode)."""
    preset: str = "none"
    """The experiment preset this config was composed with (each preset sets its name)."""
    sections: list[PresetSection] = field(default_factory=list)
    """The preset's env- and algorithm-specific values; :func:`finalize` applies and clears them."""


def _registries() -> dict[str, dict[str, type]]:
    from phalanx.algorithms import ALGOS
    from phalanx.envs.configs import ENVS

    return {"env": ENVS, "algo": ALGOS}


def _fraction_of(total: int, share: float) -> int:
    """``${frac:${train.total_frames},0.5}`` in YAML: an integer share of another value."""
    return int(float(total) * float(share))


def family_names(algo_name: str) -> list[str]:
    """``algo_name`` and the registered algorithms its config derives from (nearest first)."""
    registry = _registries()["algo"]
    schema = registry[algo_name]
    names = {config: name for name, config in registry.items()}
    return [names[base] for base in schema.__mro__ if base in names]


def _names(value: Any) -> list[str]:
    return [str(name) for name in (value if isinstance(value, (list, tuple)) else [value])]


def section_applies(when: dict[str, Any], env_name: str, algo_name: str) -> bool:
    """Whether a section's ``when`` matches the env and algorithm (unknown keys or names raise)."""
    registries = _registries()
    known = {"env": registries["env"], "algo": registries["algo"], "family": registries["algo"]}
    chosen = {"env": [env_name], "algo": [algo_name], "family": family_names(algo_name)}
    matches = True
    for key, value in when.items():
        if key not in WHEN_KEYS:
            raise ValueError(f"a preset section's when has key {key!r}; known: {WHEN_KEYS}.")
        names = _names(value)
        unknown = sorted(set(names) - set(known[key]))
        if unknown:
            raise ValueError(
                f"a preset section's when names {key} {unknown}; known: {sorted(known[key])}."
            )
        matches = matches and bool(set(names) & set(chosen[key]))
    return matches


#: keys of free-form keyword arguments (``Dict[str, Any]``): ``key={...}`` sets entries there.
FREE_FORM_KEYS = ("env.extra",)


def hydra_overrides(overrides: list[str] | tuple[str, ...]) -> list[str]:
    """``overrides`` with ``env.extra={...}`` written as Hydra's ``++env.extra={...}``, which
    may add keys (plain ``key=`` may only change existing ones, and ``extra`` starts empty)."""
    return [
        f"++{override}"
        if override.split("=", 1)[0] in FREE_FORM_KEYS and "=" in override
        else override
        for override in overrides
    ]


def value_overrides(overrides: list[str] | tuple[str, ...]) -> list:
    """The parsed command-line overrides that set values (not group choices nor ``hydra.*``)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parsed = OverridesParser.create().parse_overrides(list(overrides))
    return [
        override
        for override in parsed
        if override.key_or_group not in ("env", "algo", "experiment")
        and not override.key_or_group.startswith("hydra")
        and "/" not in override.key_or_group
    ]


def _apply_overrides(cfg: DictConfig, overrides: list) -> None:
    """Set the command line's values again over the sections (Hydra has applied them once, so
    a deletion stays as it is and ``+key=`` sets the key it added)."""
    for override in overrides:
        if override.is_delete():
            continue
        add = override.is_add() or override.is_force_add()
        OmegaConf.update(cfg, override.key_or_group, override.value(), merge=True, force_add=add)


def _leaves(node: Any, prefix: str = "") -> dict[str, Any]:
    """Dotted keys -> values of a plain container (lists and empty dicts are leaves)."""
    if not isinstance(node, dict) or not node:
        return {prefix: node}
    leaves = {}
    for key, value in node.items():
        leaves.update(_leaves(value, f"{prefix}{key}" if not prefix else f"{prefix}.{key}"))
    return leaves


COMMAND_LINE = "command line"


def finalize(
    cfg: DictConfig, overrides: list[str] | tuple[str, ...] = ()
) -> tuple[DictConfig, dict[str, str]]:
    """``cfg`` with its preset's matching ``sections`` applied, then the command line's value
    ``overrides`` again (they win), ``sections`` cleared; and :func:`value_sources`."""
    env_name = schema_name(cfg.env, _registries()["env"])
    algo_name = schema_name(cfg.algo, _registries()["algo"])
    preset_file = f"experiment/{cfg.preset}.yaml"
    origin: dict[str, str] = {}
    struct = OmegaConf.is_struct(cfg)
    OmegaConf.set_struct(cfg, False)  # free-form dict fields take new keys; schemas stay closed
    for section in cfg.sections:
        when = OmegaConf.to_container(section.when)
        if not section_applies(when, env_name, algo_name):
            continue
        values = OmegaConf.to_container(section["values"], resolve=False)
        cfg = OmegaConf.merge(cfg, values)
        label = ", ".join(f"{key}={'|'.join(_names(v))}" for key, v in when.items())
        origin.update({key: f"{preset_file} [{label}]" for key in _leaves(values)})
    parsed = value_overrides(overrides)
    _apply_overrides(cfg, parsed)
    cfg.sections = []
    OmegaConf.set_struct(cfg, struct)
    origin.update({override.key_or_group: COMMAND_LINE for override in parsed})
    return cfg, value_sources(cfg, env_name, algo_name, origin)


def _preset_keys(preset: str) -> set[str]:
    path = CONFIG_DIR / "experiment" / f"{preset}.yaml"
    if not path.is_file():
        return set()
    values = OmegaConf.to_container(OmegaConf.load(path), resolve=False)
    return set(_leaves({k: v for k, v in values.items() if k not in ("defaults", "sections")}))


def value_sources(
    cfg: DictConfig, env_name: str, algo_name: str, origin: dict[str, str]
) -> dict[str, str]:
    """Dotted key -> where its value came from, for every value that differs from the schema's
    default: ``command line``, ``experiment/<preset>.yaml`` (or one of its sections, named by
    its ``when``) or the group file (``env/<name>.yaml``, ``algo/<name>.yaml``)."""
    registries = _registries()
    schema = OmegaConf.structured(PhalanxConfig)
    schema.env = OmegaConf.structured(registries["env"][env_name])
    schema.algo = OmegaConf.structured(registries["algo"][algo_name])
    defaults = _leaves(OmegaConf.to_container(schema, resolve=False))
    values = _leaves(OmegaConf.to_container(cfg, resolve=True))
    preset_keys = _preset_keys(cfg.preset)
    groups = {"env": f"env/{env_name}.yaml", "algo": f"algo/{algo_name}.yaml"}
    sources = {}
    for key, value in values.items():
        if key in defaults and defaults[key] == value:
            continue
        found = [origin[k] for k in origin if key == k or key.startswith(f"{k}.")]
        if found:
            sources[key] = found[-1]
        elif any(key == k or key.startswith(f"{k}.") for k in preset_keys):
            sources[key] = f"experiment/{cfg.preset}.yaml"
        else:
            sources[key] = groups.get(key.split(".", 1)[0], "config.yaml")
    return sources


def annotated_yaml(saved: DictConfig, sources: dict[str, str]) -> str:
    """``saved`` as YAML with ``# <source>`` after every line whose value :func:`value_sources`
    traced (a leaf inside a list is annotated on its list's line)."""
    lines, stack = [], []
    for line in OmegaConf.to_yaml(saved).splitlines():
        stripped = line.lstrip()
        indent = len(line) - len(stripped)
        if stripped.startswith("- ") or ":" not in stripped:
            lines.append(line)
            continue
        while stack and stack[-1][0] >= indent:
            stack.pop()
        key = stripped.split(":", 1)[0]
        stack.append((indent, key))
        path = ".".join(part for _, part in stack)
        lines.append(f"{line}  # {sources[path]}" if path in sources else line)
    return "\n".join(lines) + "\n"


def read_sources(path: str | Path) -> dict[str, str]:
    """The sources :func:`annotated_yaml` wrote into a run's ``config.yaml``."""
    sources, stack = {}, []
    for line in Path(path).read_text().splitlines():
        stripped = line.lstrip()
        indent = len(line) - len(stripped)
        if stripped.startswith("- ") or ":" not in stripped:
            continue
        while stack and stack[-1][0] >= indent:
            stack.pop()
        stack.append((indent, stripped.split(":", 1)[0]))
        if "  # " in stripped:
            sources[".".join(part for _, part in stack)] = stripped.rsplit("  # ", 1)[1]
    return sources


def register_configs() -> None:
    """Store the root schema and every entry of every registry in Hydra's ConfigStore.

    Entry ``<name>`` of group ``<group>`` is stored as ``<group>/<name>_config``; the YAML file
    ``configs/<group>/<name>.yaml`` starts with ``defaults: [<name>_config, _self_]``. Also
    registers the ``frac`` resolver the presets use (``${frac:${train.total_frames},0.5}``).
    """
    OmegaConf.register_new_resolver("frac", _fraction_of, replace=True)
    store = ConfigStore.instance()
    store.store(name="phalanx_config", node=PhalanxConfig)
    for group, registry in _registries().items():
        for name, schema in registry.items():
            store.store(group=group, name=f"{name}_config", node=schema)


def compose(overrides: list[str] | tuple[str, ...] = ()) -> DictConfig:
    """The composed root config for ``overrides`` (Hydra syntax), as ``phalanx train`` gets it
    (:func:`finalize` applied)."""
    return compose_with_sources(overrides)[0]


def compose_with_sources(
    overrides: list[str] | tuple[str, ...] = (),
) -> tuple[DictConfig, dict[str, str]]:
    """:func:`compose` and where each non-default value came from (:func:`value_sources`)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    register_configs()
    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        overrides = hydra_overrides(overrides)
        cfg = hydra_compose(config_name="config", overrides=overrides)
    return finalize(cfg, overrides)


def load(path: str | Path) -> DictConfig:
    """A run's saved ``config.yaml`` merged into the schemas (types and keys checked again)."""
    from phalanx.algorithms import ALGOS
    from phalanx.envs.configs import ENVS

    saved = OmegaConf.load(path)
    env_name, algo_name = saved.get("env_name"), saved.get("algo_name")
    if env_name not in ENVS or algo_name not in ALGOS:
        raise ValueError(
            f"{path} names env {env_name!r} and algo {algo_name!r}; known envs: "
            f"{sorted(ENVS)}, algos: {sorted(ALGOS)}."
        )
    schema = OmegaConf.structured(PhalanxConfig)
    schema.env = OmegaConf.structured(ENVS[env_name])
    schema.algo = OmegaConf.structured(ALGOS[algo_name])
    body = {key: value for key, value in saved.items() if key not in ("env_name", "algo_name")}
    return OmegaConf.merge(schema, assist_from_algo(body))


def assist_from_algo(body: dict[str, Any]) -> dict[str, Any]:
    """Configs saved when the assists were algorithm options (``algo.exploration.empty_view``,
    greedy ``search``) name them as ``assist``, so those runs still load."""
    algo = body.get("algo", {})
    algo = OmegaConf.to_container(algo) if OmegaConf.is_config(algo) else dict(algo)
    exploration = dict(algo.get("exploration", {}))
    if "empty_view" not in exploration and "search" not in algo:
        return body
    empty_view = exploration.pop("empty_view", "policy")
    if "exploration" in algo:
        algo["exploration"] = exploration
    if algo.pop("search", False):
        empty_view, algo["reachable_only"] = "search", True
    return {**body, "algo": algo, "assist": "none" if empty_view == "policy" else empty_view}


def assist_override(key: str, value: str) -> list[tuple[str, str]]:
    """A recorded override in today's keys: ``algo.exploration.empty_view=X`` -> ``assist=X``
    (``policy`` -> ``none``), ``algo.search=true`` -> ``assist=search`` and
    ``algo.reachable_only=true``; any other override as it is."""
    if key == "algo.exploration.empty_view":
        return [("assist", "none" if value == "policy" else value)]
    if key == "algo.search":
        return [("assist", "search"), ("algo.reachable_only", "true")] if value == "true" else []
    return [(key, value)]


def to_saved(cfg: DictConfig, *, env_name: str, algo_name: str) -> DictConfig:
    """The resolved config as written to ``<run_dir>/config.yaml`` (with the group choices)."""
    resolved = OmegaConf.to_container(cfg, resolve=True)
    return OmegaConf.create({"env_name": env_name, "algo_name": algo_name, **resolved})


def schema_name(node: DictConfig, registry: dict[str, type]) -> str:
    """The registry name of a composed group node (by its dataclass type)."""
    object_type = OmegaConf.get_type(node)
    for name, schema in registry.items():
        if schema is object_type:
            return name
    raise ValueError(f"config node of type {object_type} is in no registry {sorted(registry)}.")


def validate(cfg: DictConfig) -> None:
    """Check the values the schemas cannot (choices, sizes); raises one clear ``ValueError``."""
    if cfg.device not in DEVICES:
        raise ValueError(f"device must be one of {DEVICES}, got {cfg.device!r}.")
    from phalanx.modules.assist import ASSISTS

    if cfg.assist not in ASSISTS:
        raise ValueError(f"assist must be one of {ASSISTS}, got {cfg.assist!r}.")
    if cfg.logger.backend not in LOGGER_BACKENDS:
        raise ValueError(
            f"logger.backend must be one of {LOGGER_BACKENDS}, got {cfg.logger.backend!r}."
        )
    positive = ("collector.num_envs", "train.total_frames", "train.checkpoint_every")
    scalar = ("eval.episodes", "eval.final_episodes", "eval.gif_fps", "eval.zero_shot_episodes")
    for key in (*positive, *scalar):
        value = OmegaConf.select(cfg, key)
        if value < 1:
            raise ValueError(f"{key} must be a positive integer, got {value}.")
    _check_workers(cfg)
    for key in ("collector.frames_per_batch", "eval.num_envs", "threads"):
        value = OmegaConf.select(cfg, key)
        if value is not None and value < 1:
            raise ValueError(f"{key} must be a positive integer or null, got {value}.")
    _check_share("opponent_mix", cfg.opponent_mix)
    _check_opponent_env(cfg)
    _validate_schedule(cfg)
    _validate_env_schedule(cfg)
    if cfg.eval.zero_shot and "shape" not in cfg.env:
        raise ValueError(
            f"eval.zero_shot={list(cfg.eval.zero_shot)} needs an env with shapes (env=formation)."
        )
    if cfg.eval.every < 0:
        raise ValueError(f"eval.every must be >= 0, got {cfg.eval.every}.")
    if cfg.eval.select not in SELECTIONS:
        raise ValueError(f"eval.select must be one of {SELECTIONS}, got {cfg.eval.select!r}.")
    if cfg.eval.select == "best" and not cfg.eval.every:
        raise ValueError("eval.select=best needs periodic evaluations (eval.every > 0), got 0.")
    _check_select_by(cfg)
    if cfg.eval.select == "best" and cfg.eval.validation_seed_offset == cfg.eval.seed_offset:
        raise ValueError(
            f"eval.validation_seed_offset={cfg.eval.validation_seed_offset} equals "
            "eval.seed_offset: the selection would see the final evaluation's episodes."
        )
    OmegaConf.to_object(cfg.env)
    eval_env_config(cfg)
    OmegaConf.to_object(cfg.algo)


def _check_select_by(cfg: DictConfig) -> None:
    """``eval.select_by=worst`` ranks periodic evaluations against a mix of bots."""
    select_by = cfg.eval.select_by
    if select_by not in SELECT_SCORES:
        raise ValueError(f"eval.select_by must be one of {SELECT_SCORES}, got {select_by!r}.")
    if select_by == "pooled":
        return
    if cfg.eval.select != "best":
        raise ValueError(
            f"eval.select_by=worst ranks the periodic evaluations; it needs eval.select=best, "
            f"got {cfg.eval.select!r}."
        )
    opponent = cfg.eval.opponent or cfg.opponent
    if opponent not in BOT_MIXES:
        raise ValueError(
            f"eval.select_by=worst needs a two-team evaluation against a mix of bots "
            f"(eval.opponent={' or '.join(BOT_MIXES)}), got the opponent {opponent!r}."
        )


def _check_workers(cfg: DictConfig) -> None:
    """``num_workers`` splits the sub-envs evenly; bots that play some sub-envs only (an
    opponent mix) are laid out over the whole batch, so they need one collector."""
    workers, num_envs = cfg.collector.num_workers, cfg.collector.num_envs
    if workers < 1 or num_envs % workers:
        raise ValueError(
            f"collector.num_workers must be a positive divisor of collector.num_envs={num_envs}, "
            f"got {workers}."
        )
    if cfg.collector.backend not in ("local", "ray"):
        raise ValueError(
            f"collector.backend must be 'local' or 'ray', got {cfg.collector.backend!r}."
        )
    if cfg.collector.backend == "ray" and importlib.util.find_spec("ray") is None:
        raise ValueError(
            "collector.backend=ray needs Ray, which is not installed: pip install -e '.[ray]'."
        )
    opponents = [cfg.opponent, *(phase.opponent for phase in cfg.opponent_schedule)]
    mixes = [opponent for opponent in opponents if opponent.startswith("self+")]
    distributed = workers > 1 or cfg.collector.backend == "ray"
    if distributed and mixes:
        raise ValueError(
            f"collector.num_workers={workers} (backend {cfg.collector.backend}) cannot split an "
            f"opponent mix over sub-envs ({', '.join(mixes)}); use one local collector "
            "(collector.num_workers=1 collector.backend=local)."
        )


def _check_opponent_env(cfg: DictConfig) -> None:
    """Opponents are for two-team envs: on formation they would be recorded but ignored."""
    from phalanx.envs.configs import ENVS

    two_teams = ENVS[schema_name(cfg.env, ENVS)].task != "formation"
    chosen = [("opponent", cfg.opponent != "self"), ("eval.opponent", cfg.eval.opponent)]
    chosen.append(("opponent_schedule", bool(cfg.opponent_schedule)))
    for key, used in chosen:
        if used and not two_teams:
            raise ValueError(f"{key} is for two-team envs (battle); formation has no opponent.")


def _check_share(key: str, value: float) -> None:
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"{key} must be in [0, 1], got {value}.")


def _validate_schedule(cfg: DictConfig) -> None:
    previous = 0
    for index, phase in enumerate(cfg.opponent_schedule):
        if phase.from_frames <= previous:
            raise ValueError(
                f"opponent_schedule[{index}].from_frames must be positive and above the "
                f"previous phase's ({previous}), got {phase.from_frames}."
            )
        _check_share(f"opponent_schedule[{index}].opponent_mix", phase.opponent_mix)
        previous = phase.from_frames


def _validate_env_schedule(cfg: DictConfig) -> None:
    from phalanx.envs.configs import ENVS

    if cfg.env_schedule and ENVS[schema_name(cfg.env, ENVS)].task != "formation":
        raise ValueError("env_schedule is for formation envs; this env has no size curriculum.")
    previous = 0
    for index, phase in enumerate(cfg.env_schedule):
        name = f"env_schedule[{index}]"
        if phase.from_frames <= previous or phase.from_frames >= cfg.train.total_frames:
            raise ValueError(
                f"{name}.from_frames must be above the previous phase's ({previous}) and below "
                f"train.total_frames={cfg.train.total_frames}, got {phase.from_frames}."
            )
        unknown = sorted(set(phase.env) - set(SCHEDULED_ENV_KEYS))
        if unknown:
            raise ValueError(
                f"{name}.env cannot set {', '.join(unknown)}; a phase sets any of "
                f"{', '.join(SCHEDULED_ENV_KEYS)}."
            )
        if phase.updates_per_batch is not None and phase.updates_per_batch < 1:
            raise ValueError(
                f"{name}.updates_per_batch must be positive or null, got {phase.updates_per_batch}."
            )
        previous = phase.from_frames


def phase_config(cfg: DictConfig, frames: int | None) -> DictConfig:
    """``cfg`` as it trains after ``frames`` frames: the changes of every ``env_schedule``
    phase reached applied to ``env`` and ``algo.updates_per_batch`` (``None``: every phase,
    the env the run ends on). ``cfg`` itself when there is no schedule."""
    reached = [phase for phase in cfg.env_schedule if frames is None or frames >= phase.from_frames]
    if not reached:
        return cfg
    phased = copy.deepcopy(cfg)
    phased.env = OmegaConf.merge(cfg.env, *(phase.env for phase in reached))
    for phase in reached:
        # the bots (random, greedy) have no updates to schedule
        if phase.updates_per_batch is not None and "updates_per_batch" in phased.algo:
            phased.algo.updates_per_batch = phase.updates_per_batch
    return phased


def training_opponent(cfg: DictConfig, frames: int) -> tuple[str, float]:
    """``(opponent, opponent_mix)`` of the training opponent after ``frames`` frames."""
    opponent, mix = cfg.opponent, cfg.opponent_mix
    for phase in cfg.opponent_schedule:
        if frames >= phase.from_frames:
            opponent, mix = phase.opponent, phase.opponent_mix
    return str(opponent), float(mix)


def next_switch(cfg: DictConfig, frames: int) -> int | None:
    """Frames of the next ``opponent_schedule`` or ``env_schedule`` phase after ``frames``,
    ``None`` when none."""
    phases = [*cfg.opponent_schedule, *cfg.env_schedule]
    later = [phase.from_frames for phase in phases if phase.from_frames > frames]
    return min(later) if later else None


def eval_num_envs(cfg: DictConfig) -> int:
    """Sub-envs of the evaluation env (training and ``phalanx evaluate`` alike)."""
    return cfg.eval.num_envs or min(cfg.eval.episodes, 32)


def eval_env_node(cfg: DictConfig) -> DictConfig:
    """The evaluation env's config node: the env the run ends on (the last ``env_schedule``
    phase's, else ``env``) with the ``eval.env`` changes applied."""
    return OmegaConf.merge(phase_config(cfg, None).env, cfg.eval.env)


def eval_env_config(cfg: DictConfig):
    """The env config of the evaluation env (:func:`eval_env_node` as its dataclass)."""
    return OmegaConf.to_object(eval_env_node(cfg))
