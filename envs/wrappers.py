"""External multi-agent envs (MAgent2, VMAS, any PettingZoo parallel env) as Phalanx envs.

Each factory returns a torchrl env whose groups carry what the Phalanx learners read (the keys
every Phalanx env emits), as far as the external env allows:

==========================  ==================================  ==================================
key                         shape                               notes
==========================  ==================================  ==================================
``(group, "observation")``  ``[B, n, C, H, W]`` or ``[B, n, D]``  float; images channel-first
``(group, "features")``     ``[B, n, F]`` float32               the env's, else the agent id
``(group, "action")``       ``[B, n]`` int64                    discrete (categorical) actions
``(group, "reward")``       ``[B, n, 1]`` float32
``(group, "done")`` etc.    ``[B, n, 1]`` bool                  also ``terminated``/``truncated``
``(group, "alive")``        ``[B, n]`` bool                     False once the agent is out
root ``done`` etc.          ``[B, 1]`` bool                     the episode is over
==========================  ==================================  ==================================

Everything else follows torchrl's conventions (for example PettingZoo's ``(group, "mask")`` and
``(group, "action_mask")``, VMAS's ``(group, "info", ...)``). ``B`` is ``num_envs``: MAgent2 and
PettingZoo envs run ``num_envs`` copies in a torchrl :class:`~torchrl.envs.SerialEnv` (or in
worker processes with ``parallel=True``); VMAS is batched natively.

Each factory returns an :class:`ExternalEnv` (a ``TransformedEnv``) with ``env.group_map`` and
``env.render(env_index)`` (``[H, W, 3]`` uint8; MAgent2 drawn with
:func:`~phalanx.envs.render.draw_grid`, VMAS and PettingZoo with their own ``rgb_array`` mode).

A missing optional package raises one :class:`ImportError` naming what to install.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import warnings
from collections.abc import Callable, Mapping
from types import ModuleType
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, TensorSpec
from torchrl.envs import (
    Compose,
    EnvBase,
    ParallelEnv,
    PermuteTransform,
    SerialEnv,
    StepCounter,
    Transform,
    TransformedEnv,
)
from torchrl.envs.libs.pettingzoo import PettingZooWrapper

#: smallest MAgent2 battle map (its generator refuses smaller ones).
MAGENT2_MIN_MAP_SIZE = 12
DONE_KEYS = ("done", "terminated", "truncated")


def _require(module: str, *, needed_by: str, install: str) -> ModuleType:
    """Import ``module`` or raise one ImportError sentence saying what to install."""
    try:
        return importlib.import_module(module)
    except ImportError:
        package = module.split(".")[0]
        raise ImportError(
            f"{needed_by} needs the optional package {package!r}, which is not installed: "
            f"run `{install}`."
        ) from None


def _check_positive(**values: int) -> None:
    for name, value in values.items():
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be a positive integer, got {value!r}.")


#: plane of an agent's own team's hp in MAgent2's view (walls, own presence, own hp, ...).
MAGENT2_OWN_HP = 2


class AliveFlag(Transform):
    """Adds ``(group, "alive")`` ``[*B, n]`` bool to every group.

    Args:
        groups: the groups to flag.
        from_terminated: ``True``: alive = not ``(group, "terminated")`` (agents that died or
            left stay flagged out; agents only truncated at the time limit are still alive).
            ``False``: every agent is always alive (envs where agents never drop out).
        hp_plane: instead, alive = the agent's own hp > 0, read at the centre of plane
            ``hp_plane`` of its ``[C, S, S]`` view (MAgent2, whose game end terminates every
            agent, the winners' survivors too; a removed agent's view is all zeros).
    """

    def __init__(
        self, groups: list[str], *, from_terminated: bool, hp_plane: int | None = None
    ) -> None:
        super().__init__(in_keys=[], out_keys=[(group, "alive") for group in groups])
        self.groups = list(groups)
        self.from_terminated = from_terminated
        self.hp_plane = hp_plane

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        for group in self.groups:
            if self.hp_plane is not None:
                view = next_tensordict.get((group, "observation"))
                centre = view.shape[-1] // 2
                alive = view[..., self.hp_plane, centre, centre] > 0
            elif self.from_terminated:
                alive = ~next_tensordict.get((group, "terminated")).squeeze(-1)
            else:
                shape = next_tensordict.get(group).batch_size
                alive = torch.ones(shape, dtype=torch.bool, device=next_tensordict.device)
            next_tensordict.set((group, "alive"), alive)
        return next_tensordict

    def _reset(
        self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
    ) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        for group in self.groups:
            group_spec = observation_spec[group]
            group_spec["alive"] = Categorical(
                2, shape=group_spec.shape, dtype=torch.bool, device=group_spec.device
            )
        return observation_spec


class AgentIdFeatures(Transform):
    """Adds ``(group, "features")`` float32 ``[*B, n, 1]``: the agent id ``i / (n - 1)``.

    External envs have no per-agent feature vector; this one (the last feature of BattleEnv
    too) tells apart agents that share a network, and gives every group the ``features`` key
    the Phalanx Q-networks read.

    Args:
        group_sizes: group -> number of agents ``n``.
    """

    def __init__(self, group_sizes: Mapping[str, int]) -> None:
        super().__init__(in_keys=[], out_keys=[(group, "features") for group in group_sizes])
        self.group_sizes = dict(group_sizes)

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        for group, n in self.group_sizes.items():
            shape = next_tensordict.get(group).batch_size
            ids = torch.arange(n, dtype=torch.float32, device=next_tensordict.device)
            ids = ids / max(n - 1, 1)
            next_tensordict.set((group, "features"), ids.expand(shape).unsqueeze(-1).clone())
        return next_tensordict

    def _reset(
        self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
    ) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        for group in self.group_sizes:
            group_spec = observation_spec[group]
            group_spec["features"] = Bounded(
                0.0,
                1.0,
                shape=(*group_spec.shape, 1),
                dtype=torch.float32,
                device=group_spec.device,
            )
        return observation_spec


class ExpandRootDone(Transform):
    """Copies the root ``done``/``terminated``/``truncated`` ``[*B, 1]`` to every group.

    For envs (VMAS) whose episode ends for all agents at once: each group gets the same flags
    as ``[*B, n, 1]``, so learners that read per-agent done keys run unchanged.

    Args:
        group_sizes: group -> number of agents ``n``.
    """

    def __init__(self, group_sizes: Mapping[str, int]) -> None:
        super().__init__(in_keys=[], out_keys=[])
        self.group_sizes = dict(group_sizes)

    def _root_keys(self, tensordict: TensorDictBase) -> list[str]:
        present = set(tensordict.keys())
        return [key for key in DONE_KEYS if key in present]

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        batch = next_tensordict.batch_size
        for key in self._root_keys(next_tensordict):
            root = next_tensordict.get(key)
            for group, n in self.group_sizes.items():
                flag = root.unsqueeze(-2).expand(*batch, n, 1).clone()
                next_tensordict.set((group, key), flag)
        return next_tensordict

    def _reset(
        self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
    ) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_done_spec(self, done_spec: Composite) -> Composite:
        batch = done_spec.shape
        present = set(done_spec.keys())
        root_keys = [key for key in DONE_KEYS if key in present]
        for group, n in self.group_sizes.items():
            entries = {
                key: Categorical(2, shape=(*batch, n, 1), dtype=torch.bool, device=done_spec.device)
                for key in root_keys
            }
            done_spec[group] = Composite(entries, shape=(*batch, n), device=done_spec.device)
        return done_spec


def _group_sizes(env: EnvBase) -> dict[str, int]:
    """Group -> number of agents, read from a (possibly batched) env's action spec."""
    spec = env.full_action_spec
    return {group: spec[group].shape[-1] for group in list(spec.keys())}


class FlattenDictObservation(Transform):
    """Lifts the entries of a Dict observation one level up in each group.

    ``(group, "observation", key)`` becomes ``(group, key)``, so a PettingZoo env whose agents
    see ``Dict(observation=..., features=...)`` (ours, see :mod:`phalanx.envs.pettingzoo_api`)
    gives the Phalanx keys ``(group, "observation")`` and ``(group, "features")``.

    Args:
        groups: the groups whose ``observation`` is a Composite.
    """

    def __init__(self, groups: list[str]) -> None:
        super().__init__(in_keys=[], out_keys=[])
        self.groups = list(groups)

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        for group in self.groups:
            group_td = next_tensordict.get(group)
            group_td.update(group_td.pop("observation"))
        return next_tensordict

    def _reset(
        self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
    ) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        for group in self.groups:
            group_spec = observation_spec[group]
            entries = group_spec["observation"]
            del group_spec["observation"]
            clashes = set(entries.keys()) & set(group_spec.keys())
            if clashes:
                raise ValueError(
                    f"group {group!r}: Dict observation keys {sorted(clashes)} clash with "
                    "the group's other entries."
                )
            for key in list(entries.keys()):
                group_spec[key] = entries[key]
        return observation_spec


def _entries_after_flatten(group_spec: Composite, flatten: bool) -> set[str]:
    entries = set(group_spec.keys())
    if flatten:
        entries |= set(group_spec["observation"].keys())
    return entries


def _check_discrete(env: EnvBase, source: str) -> None:
    for group in _group_sizes(env):
        spec: TensorSpec = env.full_action_spec[group, "action"]
        if not isinstance(spec, Categorical):
            raise ValueError(
                f"{source}: group {group!r} has {type(spec).__name__} actions; Phalanx learners "
                "need discrete actions (a gymnasium Discrete space)."
            )


class _PettingZooWrapper(PettingZooWrapper):
    """torchrl's PettingZooWrapper that, stepped after its episode ended (no agent left in
    ``env.agents``), repeats that last step with zero rewards instead of stepping the PettingZoo
    env, which MAgent2's engine answers with a segfault. A batched env steps every copy, also
    the finished ones that wait for the others in an evaluation round."""

    _ended: TensorDictBase | None = None

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        if self._ended is not None and self.parallel and not self._env.agents:
            repeat = self._ended.clone()
            for key in self.reward_keys:
                repeat.get(key).zero_()
            return repeat
        self._ended = super()._step(tensordict)
        return self._ended

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        self._ended = None
        return super()._reset(tensordict, **kwargs)


def _pettingzoo_env(factory, *, device: torch.device | str, seed: int | None) -> EnvBase:
    """One PettingZoo parallel env (built by ``factory()``) as a torchrl env with batch ``[]``."""
    with warnings.catch_warnings():
        # torchrl 0.14 warns on every PettingZoo other than 1.24.3; pyproject.toml asks >= 1.27.
        warnings.filterwarnings("ignore", message="PettingZoo in TorchRL is tested")
        return _PettingZooWrapper(
            env=factory(),
            use_mask=True,
            done_on_any=False,
            categorical_actions=True,
            seed=seed,
            device=device,
        )


class _SerialEnv(SerialEnv):
    """torchrl's SerialEnv, with ``AttributeError`` for unknown attributes while no copy runs.

    torchrl 0.14's ``SerialEnv.__getattr__`` looks the attribute up on every copy; before
    ``start()`` or after ``close()`` the copies are gone and it recurses until RecursionError,
    so ``hasattr(env, "generator")`` crashes instead of answering False.
    """

    def __getattr__(self, attr: str) -> Any:
        if "_envs" not in self.__dict__ and attr not in self.__dir__():
            raise AttributeError(f"{attr!r}: the SerialEnv copies are not running.")
        return super().__getattr__(attr)


def _batched(
    factory, *, num_envs: int, parallel: bool, device: torch.device | str, seed: int | None
) -> tuple[EnvBase, dict[str, list[str]]]:
    """``num_envs`` copies in a Serial/ParallelEnv, and the copies' ``group_map``.

    One copy is built here first: its errors surface in this process (not in a worker), and
    it tells the group map, which a batched env only reports per copy. The copies are started
    at once (worker processes with ``parallel``).
    """
    make_one = functools.partial(_pettingzoo_env, factory, device=device, seed=seed)
    probe = make_one()
    group_map = {group: list(agents) for group, agents in probe.group_map.items()}
    probe.close()
    batch_cls = ParallelEnv if parallel else _SerialEnv
    env = batch_cls(num_envs, make_one, device=device)
    env.start()
    if seed is not None:
        env.set_seed(seed)
    return env, group_map


class ExternalEnv(TransformedEnv):
    """An external env with the Phalanx transforms, its ``group_map`` and ``render(env_index)``.

    Args:
        env: the torchrl env (a Serial/ParallelEnv of PettingZoo copies, or a VmasEnv).
        transform: the Phalanx transforms.
        group_map: group -> agent names (a batched env only reports one per copy).
        renderer: ``renderer(env, env_index) -> [H, W, 3]`` uint8 frame of one copy.
    """

    def __init__(
        self,
        env: EnvBase,
        transform: Transform,
        *,
        group_map: dict[str, list[str]],
        renderer: Callable[[EnvBase, int], np.ndarray],
    ) -> None:
        super().__init__(env, transform)
        self.group_map = group_map
        self._renderer = renderer

    def render(self, env_index: int = 0) -> np.ndarray:
        """RGB frame ``[H, W, 3]`` uint8 of copy ``env_index``."""
        if not 0 <= env_index < self.batch_size.numel():
            raise ValueError(f"env_index {env_index} is outside 0..{self.batch_size.numel() - 1}.")
        return self._renderer(self.base_env, env_index)


def _copy(batched: EnvBase, env_index: int) -> EnvBase:
    """The torchrl PettingZooWrapper of copy ``env_index`` of a SerialEnv."""
    if isinstance(batched, ParallelEnv):
        raise ValueError("render() needs parallel=False: the copies live in worker processes.")
    return batched._envs[env_index]


def _render_magent2_battle(batched: EnvBase, env_index: int) -> np.ndarray:
    """MAgent2's global state drawn with :func:`~phalanx.envs.render.draw_grid`."""
    from .render import draw_grid

    # read like MAgent2's state(), which fails once a team has no agent left: positions are
    # [x, y], drawn as [row, col] = [y, x] so red stands west as in MAgent2's own frames; an
    # agent's hp is the centre of its own view's hp plane
    raw = _copy(batched, env_index)._env.unwrapped
    positions, teams, hp = [], [], []
    for team, handle in enumerate(raw._all_handles[:2]):
        cells = np.asarray(raw.env.get_pos(handle), dtype=np.int64).reshape(-1, 2)[:, ::-1]
        view, _ = raw.env.get_observation(handle)
        positions.append(cells)
        teams.append(np.full(len(cells), team))
        hp.append(view[:, view.shape[1] // 2, view.shape[2] // 2, 2])
    return draw_grid(
        walls=raw.base_state[..., 0].T > 0,
        landmarks=[],
        positions=np.concatenate(positions),
        teams=np.concatenate(teams),
        hp=np.concatenate(hp),
    )


def _render_pettingzoo(batched: EnvBase, env_index: int) -> np.ndarray:
    raw = _copy(batched, env_index)._env
    if getattr(raw, "render_mode", None) != "rgb_array":
        raise ValueError(
            "render() needs the PettingZoo env built with render_mode='rgb_array' "
            f"(it has {getattr(raw, 'render_mode', None)!r}); pass it to make_pettingzoo."
        )
    return np.asarray(raw.render(), dtype=np.uint8)


def _render_vmas(env: EnvBase, env_index: int) -> np.ndarray:
    return np.asarray(env._env.render(mode="rgb_array", env_index=env_index), dtype=np.uint8)


def _magent2_battle_factory(**kwargs):
    battle_v4 = _require(
        "magent2.environments.battle_v4",
        needed_by="make_magent2_battle",
        install='pip install "phalanx[magent2]"',
    )
    return battle_v4.parallel_env(**kwargs)


def make_magent2_battle(
    *,
    map_size: int = 45,
    num_envs: int = 1,
    minimap_mode: bool = False,
    max_cycles: int = 1000,
    device: torch.device | str = "cpu",
    seed: int | None = None,
    parallel: bool = False,
    **kwargs,
) -> ExternalEnv:
    """MAgent2 ``battle_v4`` through torchrl's ``PettingZooWrapper``.

    Groups ``red`` and ``blue`` (MAgent2's ``red_i``/``blue_i``), ``n`` agents each (2 per team
    at ``map_size=12``, 3 at 15, 12 at 20, 81 at 45). MAgent2's view is 13x13 (view radius 6).

    Keys (``B = num_envs``; ``C = 5`` planes, 9 with ``minimap_mode``, 37 with
    ``extra_features=True``, whose extra planes are MAgent2's feature vector tiled):
        ``(group, "observation")`` float32 ``[B, n, C, 13, 13]`` (MAgent2's HxWxC, permuted);
        ``(group, "features")`` float32 ``[B, n, 1]``: agent id ``i / (n - 1)``;
        ``(group, "action")`` int64 ``[B, n]`` in ``0..20``;
        ``(group, "reward")`` ``[B, n, 1]``; ``(group, "done"|"terminated"|"truncated")``
        ``[B, n, 1]``; ``(group, "alive")`` bool ``[B, n]`` (own hp > 0: False once dead; the
        survivors stay True when the game ends, although MAgent2 then terminates every agent);
        ``(group, "mask")`` bool ``[B, n]`` (torchrl's: still in ``env.agents``);
        root ``done``/``terminated``/``truncated`` ``[B, 1]``: True when every agent is done
        (``done_on_any=False``), i.e. at ``max_cycles`` or when MAgent2 ends the game.

    Args:
        map_size: side of the square map (>= 12).
        num_envs: copies run in a torchrl ``SerialEnv`` (``ParallelEnv`` if ``parallel``).
        minimap_mode: MAgent2's minimap planes.
        max_cycles: steps before truncation.
        device: torch device of the output tensors.
        seed: seeds every copy (torchrl offsets the seed per copy).
        parallel: run the copies in worker processes.
        **kwargs: passed to ``battle_v4.parallel_env`` (reward arguments, ``extra_features``).
    """
    _check_positive(num_envs=num_envs, max_cycles=max_cycles, map_size=map_size)
    if map_size < MAGENT2_MIN_MAP_SIZE:
        raise ValueError(f"map_size must be >= {MAGENT2_MIN_MAP_SIZE} for MAgent2, got {map_size}.")
    _require(
        "magent2.environments.battle_v4",
        needed_by="make_magent2_battle",
        install='pip install "phalanx[magent2]"',
    )
    factory = functools.partial(
        _magent2_battle_factory,
        map_size=map_size,
        minimap_mode=minimap_mode,
        max_cycles=max_cycles,
        **kwargs,
    )
    env, group_map = _batched(
        factory, num_envs=num_envs, parallel=parallel, device=device, seed=seed
    )
    groups = list(_group_sizes(env))
    if sorted(groups) != ["blue", "red"]:
        raise ValueError(f"expected MAgent2 battle groups 'red' and 'blue', got {groups}.")
    permute = PermuteTransform(
        dims=[-1, -3, -2], in_keys=[(group, "observation") for group in groups]
    )
    transforms = Compose(
        permute,
        AgentIdFeatures(_group_sizes(env)),
        AliveFlag(groups, from_terminated=True, hp_plane=MAGENT2_OWN_HP),
    )
    return ExternalEnv(env, transforms, group_map=group_map, renderer=_render_magent2_battle)


def make_vmas(
    *,
    scenario: str,
    num_envs: int,
    device: torch.device | str = "cpu",
    seed: int | None = None,
    max_steps: int = 100,
    **kwargs,
) -> ExternalEnv:
    """A VMAS scenario with discrete actions through torchrl's ``VmasEnv``.

    Groups: VMAS's default grouping, usually one group ``agents`` (``agent_i``); scenarios with
    differently named agents give one group per name prefix (see ``env.group_map``).

    Keys (``B = num_envs``, ``D`` the scenario's observation size):
        ``(group, "observation")`` float32 ``[B, n, D]``;
        ``(group, "features")`` float32 ``[B, n, 1]``: agent id ``i / (n - 1)``;
        ``(group, "action")`` int64 ``[B, n]``, VMAS's discrete actions (9 in ``navigation``);
        ``(group, "reward")`` ``[B, n, 1]``; ``(group, "done"|"terminated"|"truncated")``
        ``[B, n, 1]``, copies of the root flags (VMAS ends an episode for all agents at once);
        ``(group, "alive")`` bool ``[B, n]``, always True; ``(group, "info", ...)`` VMAS's infos;
        root ``done``/``terminated``/``truncated`` ``[B, 1]`` and ``step_count`` ``[B, 1]``:
        ``truncated`` is set after ``max_steps`` steps (torchrl ``StepCounter``), ``terminated``
        when the scenario itself ends.

    Args:
        scenario: VMAS scenario name (``"navigation"``, ``"balance"``...).
        num_envs: vectorized copies.
        device: torch device of the simulation and the output tensors.
        seed: VMAS seed.
        max_steps: steps before truncation.
        **kwargs: scenario arguments (``n_agents=4``...).
    """
    _check_positive(num_envs=num_envs, max_steps=max_steps)
    _require("vmas", needed_by="make_vmas", install='pip install "vmas==1.5.2"')
    from torchrl.envs.libs.vmas import VmasEnv

    if scenario not in VmasEnv.available_envs:
        raise ValueError(
            f"unknown VMAS scenario {scenario!r}; available: {', '.join(VmasEnv.available_envs)}."
        )
    env = VmasEnv(
        scenario=scenario,
        num_envs=num_envs,
        continuous_actions=False,
        categorical_actions=True,
        max_steps=None,
        seed=seed,
        device=device,
        **kwargs,
    )
    group_sizes = {group: len(agents) for group, agents in env.group_map.items()}
    transforms = Compose(
        StepCounter(max_steps=max_steps),
        ExpandRootDone(group_sizes),
        AgentIdFeatures(group_sizes),
        AliveFlag(list(group_sizes), from_terminated=False),
    )
    group_map = {group: list(agents) for group, agents in env.group_map.items()}
    return ExternalEnv(env, transforms, group_map=group_map, renderer=_render_vmas)


def _groups_to_permute(
    shapes: dict[str, tuple[int, ...]], channels_first: bool | None
) -> list[str]:
    """Groups whose per-agent observation ``shapes`` get permuted from HxWxC to CxHxW."""
    if channels_first is False:
        return []
    chosen = []
    for group, shape in shapes.items():
        image = len(shape) == 3
        looks_hwc = image and shape[0] == shape[1] != shape[2]
        looks_chw = image and shape[1] == shape[2] != shape[0]
        if channels_first is None:
            if looks_hwc:
                chosen.append(group)
            continue
        if not image:
            raise ValueError(
                f"channels_first needs HxWxC observations; group {group!r} has {shape}."
            )
        if looks_chw:
            raise ValueError(
                f"group {group!r}: observations {shape} are channel-first already; "
                "pass channels_first=False (or None to decide per group)."
            )
        chosen.append(group)
    return chosen


def _load_callable(env_path: str):
    module_name, sep, attribute = env_path.partition(":")
    if not sep or not module_name or not attribute:
        raise ValueError(f"env_path must look like 'package.module:callable', got {env_path!r}.")
    module = _require(
        module_name,
        needed_by=f"make_pettingzoo({env_path!r})",
        install=f"pip install {module_name.split('.')[0]}",
    )
    factory = getattr(module, attribute, None)
    if not callable(factory):
        raise ValueError(f"{env_path!r}: module {module_name!r} has no callable {attribute!r}.")
    return factory


def _parallel_factory(env_path: str, **kwargs):
    pettingzoo = _require(
        "pettingzoo", needed_by="make_pettingzoo", install='pip install "pettingzoo>=1.27"'
    )
    env = _load_callable(env_path)(**kwargs)
    if not isinstance(env, pettingzoo.ParallelEnv):
        raise ValueError(
            f"{env_path!r} built a {type(env).__name__}, not a PettingZoo ParallelEnv "
            "(for AEC envs pass their parallel_env callable)."
        )
    return env


def make_pettingzoo(
    *,
    env_path: str,
    num_envs: int = 1,
    device: torch.device | str = "cpu",
    seed: int | None = None,
    channels_first: bool | None = False,
    parallel: bool = False,
    **kwargs,
) -> ExternalEnv:
    """Any PettingZoo ``ParallelEnv`` with discrete actions, through ``PettingZooWrapper``.

    ``env_path`` is ``"package.module:callable"``; ``callable(**kwargs)`` must return a
    ``ParallelEnv``, e.g. ``"pettingzoo.classic.rps_v2:parallel_env"``,
    ``"magent2.environments.adversarial_pursuit_v4:parallel_env"`` or our own
    ``"phalanx.envs.pettingzoo_api:battle_parallel_env"``.

    Groups: torchrl's default grouping, agents ``<name>_<i>`` form group ``<name>``
    (other names get a group each); see ``env.group_map``.

    Keys (``B = num_envs``): ``(group, "observation")`` ``[B, n, *obs]`` as the env's space
    gives it (``H x W x C`` images become ``C x H x W``, see ``channels_first``);
    a Dict space's entries are lifted to ``(group, key)`` (``Dict(observation, features)``
    gives ``(group, "observation")`` and ``(group, "features")``, as our own envs);
    ``(group, "features")`` float32 ``[B, n, 1]`` agent id ``i / (n - 1)`` if the env has none;
    ``(group, "action")`` int64 ``[B, n]``;
    ``(group, "reward")`` ``[B, n, 1]``; ``(group, "done"|"terminated"|"truncated")``
    ``[B, n, 1]``; ``(group, "alive")`` bool ``[B, n]`` (False once the agent terminated);
    ``(group, "mask")`` bool ``[B, n]``; ``(group, "action_mask")`` if the env gives one;
    root ``done``/``terminated``/``truncated`` ``[B, 1]``, True when every agent is done.

    Args:
        env_path: import path of the env constructor.
        num_envs: copies run in a torchrl ``SerialEnv`` (``ParallelEnv`` if ``parallel``).
        device: torch device of the output tensors.
        seed: seeds every copy.
        channels_first: ``True``: permute the image ``(group, "observation")`` from HxWxC to
            CxHxW (an error if it is CxHxW already); ``None``: permute the groups whose
            images look HxWxC (``H == W != C``); ``False``: leave observations alone.
        parallel: run the copies in worker processes.
        **kwargs: passed to the env constructor; ``render_mode="rgb_array"`` is added when the
            constructor names a ``render_mode`` argument, so ``render(env_index)`` works.
    """
    _check_positive(num_envs=num_envs)
    parameters = inspect.signature(_load_callable(env_path)).parameters
    if "render_mode" in parameters and "render_mode" not in kwargs:
        kwargs["render_mode"] = "rgb_array"  # frames are only drawn when render() is called
    factory = functools.partial(_parallel_factory, env_path, **kwargs)
    env, group_map = _batched(
        factory, num_envs=num_envs, parallel=parallel, device=device, seed=seed
    )
    _check_discrete(env, env_path)
    groups = list(_group_sizes(env))
    spec = env.full_observation_spec
    nested = [group for group in groups if isinstance(spec[group, "observation"], Composite)]
    transforms: list[Transform] = [FlattenDictObservation(nested)] if nested else []
    views = {
        group: spec[group, "observation", "observation"]
        if group in nested
        else spec[group, "observation"]
        for group in groups
    }
    shapes = {group: tuple(view.shape[2:]) for group, view in views.items()}
    permuted = _groups_to_permute(shapes, channels_first)
    if permuted:
        observation_keys = [(group, "observation") for group in permuted]
        transforms.append(PermuteTransform(dims=[-1, -3, -2], in_keys=observation_keys))
    featureless = {
        group: n
        for group, n in _group_sizes(env).items()
        if "features" not in _entries_after_flatten(spec[group], group in nested)
    }
    if featureless:
        transforms.append(AgentIdFeatures(featureless))
    transforms.append(AliveFlag(groups, from_terminated=True))
    return ExternalEnv(env, Compose(*transforms), group_map=group_map, renderer=_render_pettingzoo)
