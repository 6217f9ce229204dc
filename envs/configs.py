"""Environment configurations: one ``@dataclass`` per Hydra ``env`` entry, beside the envs.

Each config holds the constructor arguments of one environment (field docstrings say what they
are) and builds it with ``build(*, num_envs, device, seed)``. :data:`ENVS` maps the Hydra names
(``configs/env/<name>.yaml``, which hold values only) to these classes; it is the only list to
edit when an environment is added, and the config tests parametrize over it.

``task`` tells the application which episode metrics an env reports: ``"formation"`` (root
``coverage``/``success``), ``"battle"`` (two teams, the first one learns; root ``n_alive_*`` and
``winner`` or the per-agent ``alive`` flags) or ``"generic"`` (return and steps only).

Example::

    from phalanx.envs.configs import FormationConfig

    env = FormationConfig(height=20, width=20, shape="x").build(num_envs=4, device="cpu", seed=0)
    battle = BattleConfig.from_yaml().build(num_envs=4, device="cpu", seed=0)  # env/battle.yaml
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import math
import os
from dataclasses import dataclass, field
from typing import Any, ClassVar

import torch
from phalanx.envs.battle import BattleRewards
from torchrl.envs import EnvBase


def _positive(config: object, *names: str) -> None:
    for name in names:
        value = getattr(config, name)
        if value is not None and value < 1:
            raise ValueError(
                f"env.{name} must be a positive integer, got {value} ({type(config).__name__})."
            )


def _non_negative(config: object, *names: str) -> None:
    for name in names:
        value = getattr(config, name)
        if value is not None and value < 0:
            raise ValueError(f"env.{name} must be >= 0, got {value} ({type(config).__name__}).")


def _without_layout_sizes(kwargs: dict[str, Any], sizes: tuple[str, ...]) -> dict[str, Any]:
    """A ``layout`` fixes the grid and the agents: the size fields are not passed with it."""
    if kwargs.get("layout") is None:
        return kwargs
    return {key: value for key, value in kwargs.items() if key not in sizes}


def _finite(config: object, *names: str) -> None:
    for name in names:
        value = getattr(config, name)
        if not math.isfinite(value):
            raise ValueError(f"env.{name} must be a finite number, got {value}.")


def _battle_rewards(rewards: dict[str, float]) -> BattleRewards:
    known = {f.name for f in dataclasses.fields(BattleRewards)}
    unknown = sorted(set(rewards) - known)
    if unknown:
        raise ValueError(f"env.rewards has unknown entries {unknown}; known: {sorted(known)}.")
    for name, value in rewards.items():
        if not math.isfinite(float(value)):
            raise ValueError(f"env.rewards.{name} must be a finite number, got {value}.")
    return BattleRewards(**{name: float(value) for name, value in rewards.items()})


def _fraction(config: object, name: str) -> None:
    value = getattr(config, name)
    if not 0.0 <= value < 1.0:
        raise ValueError(f"env.{name} must lie in [0, 1), got {value} ({type(config).__name__}).")


@dataclass
class EnvConfig:
    """Base of every env config: ``build`` and the episode length bound used by evaluation."""

    task: ClassVar[str] = "generic"

    def build(self, *, num_envs: int, device: torch.device | str, seed: int) -> EnvBase:
        """The batched environment, ``batch_size=[num_envs]``, on ``device``, seeded."""
        raise NotImplementedError

    @property
    def episode_limit(self) -> int:
        """Most steps an episode can last (evaluation stops there)."""
        return self.max_steps

    @classmethod
    def from_yaml(cls, path: str | os.PathLike | None = None) -> EnvConfig:
        """The config with the values of a YAML file (default ``configs/env/<name>.yaml``,
        the Hydra entry of this class); unknown keys or wrong types raise."""
        from omegaconf import OmegaConf

        if path is None:
            name = next(name for name, config in ENVS.items() if config is cls)
            path = importlib.resources.files("phalanx.configs") / "env" / f"{name}.yaml"
        values = OmegaConf.load(str(path))
        values.pop("defaults", None)
        return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(cls), values))

    def kwargs(self) -> dict[str, Any]:
        """The dataclass fields as keyword arguments (plain containers, no OmegaConf nodes)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


@dataclass
class FormationConfig(EnvConfig):
    """:class:`~phalanx.envs.formation.FormationEnv`, thesis chapter 5 (pattern formation)."""

    task: ClassVar[str] = "formation"

    height: int = 20
    """Grid rows H."""
    width: int = 20
    """Grid columns W."""
    n_agents: int | None = None
    """Agents in all (split between teams); ``None`` = one agent per landmark."""
    n_landmarks: int | None = None
    """Landmarks of a ``random`` shape (default: ``n_agents``, else about 3.1 % of the cells);
    ignored by the other shapes (they fix their own), so ``env.shape=x`` alone switches."""
    shape: str = "random"
    """Landmarks: ``random`` (a new random pattern each reset), a named shape (``x``, ``o``,
    ``house``, ``dolphin``, ``mandala``), or the path of a ``.txt`` (``#`` = landmark) or PNG."""
    n_teams: int = 1
    """Teams (1 to 5); the landmarks are split between them, groups ``team0``, ``team1``..."""
    view_radius: int = 3
    """Depth of view k: each agent sees ``(2k+1) x (2k+1)`` cells around it."""
    max_steps: int = 100
    """Steps before truncation."""
    obstacle_density: float = 0.0
    """Share of free cells turned into obstacles at each reset."""
    layout: str | None = None
    """ASCII map (``#`` wall, ``L`` landmark, ``A`` agent, ``.`` floor); it fixes the grid
    and the agents."""
    team_reward: float = 0.0
    """Share of the team's coverage gain added to every teammate's reward (0 = the thesis)."""
    approach_reward: float = 0.0
    """Potential-based shaping toward the nearest free landmark in view (0 = the thesis)."""
    idle_reward: float = 0.0
    """Added to the reward of a searching agent that ends a step where it started without
    committing: it stayed off a free landmark of its team, or its move failed (e.g. ``-0.1``;
    0 = the thesis)."""
    success_threshold: float = 0.85
    """Coverage at the episode end that counts as a success."""
    history: bool = False
    """Stack the views of steps t and t-1 (the thesis's two-frame history)."""
    history_frames: int = 2
    """Frames in that history (``t, t-1, ...``, newest first) when ``history`` is on; the
    recurrent Q-networks (``algo.recurrent``) unroll over them."""
    memory: bool = False
    """Append two planes of the agent's own memory of the episode, egocentric and coarse:
    blocks of ``(2k+1) x (2k+1)`` cells around it holding a cell it has never seen, and a cell
    it last saw as a free landmark of its team (learned memory: no rule chooses moves)."""
    position_features: bool = True
    """Give each agent its own position (row / H, col / W) among its features; ``false``
    leaves those two entries 0: the agent knows what it sees, its last action and reward."""

    def __post_init__(self) -> None:
        _positive(self, "height", "width", "n_agents", "n_landmarks", "n_teams", "max_steps")
        _non_negative(self, "view_radius")
        _finite(self, "team_reward", "approach_reward", "idle_reward", "success_threshold")
        _fraction(self, "obstacle_density")

    def build(self, *, num_envs: int, device: torch.device | str, seed: int) -> EnvBase:
        from phalanx.envs.formation import FormationEnv

        kwargs = _without_layout_sizes(self.kwargs(), ("height", "width", "n_agents", "n_teams"))
        if self.shape != "random" or self.layout is not None:
            kwargs.pop("n_landmarks")
        return FormationEnv(num_envs=num_envs, device=device, seed=seed, **kwargs)


@dataclass
class BattleConfig(EnvConfig):
    """:class:`~phalanx.envs.battle.BattleEnv`, thesis chapters 3-4 (two teams, red learns)."""

    task: ClassVar[str] = "battle"

    height: int = 24
    """Grid rows H."""
    width: int = 24
    """Grid columns W."""
    n_per_team: int = 12
    """Agents per team (groups ``red`` and ``blue``)."""
    view_radius: int = 3
    """Depth of view k: each agent sees ``(2k+1) x (2k+1)`` cells around it."""
    max_steps: int = 200
    """Steps before truncation (the thesis: 1000)."""
    hp: int = 3
    """Hits an agent survives minus one: it dies when its hp reaches 0."""
    obstacle_density: float = 0.0
    """Share of free cells turned into obstacles at each reset."""
    layout: str | None = None
    """ASCII map (``#`` wall, ``.`` floor, ``R`` red, ``B`` blue); fixes the grid and teams."""
    rewards: dict[str, float] = field(default_factory=lambda: dataclasses.asdict(BattleRewards()))
    """Reward table (names and defaults of BattleEnv's ``BattleRewards``, thesis table 4.1);
    e.g. ``env.rewards.kill=10``."""

    def __post_init__(self) -> None:
        _positive(self, "height", "width", "n_per_team", "max_steps", "hp")
        _non_negative(self, "view_radius")
        _fraction(self, "obstacle_density")
        _battle_rewards(dict(self.rewards))

    def build(self, *, num_envs: int, device: torch.device | str, seed: int) -> EnvBase:
        from phalanx.envs.battle import BattleEnv

        kwargs = _without_layout_sizes(self.kwargs(), ("height", "width", "n_per_team"))
        kwargs["rewards"] = _battle_rewards(self.rewards)
        return BattleEnv(num_envs=num_envs, device=device, seed=seed, **kwargs)


@dataclass
class MAgent2BattleConfig(EnvConfig):
    """MAgent2 ``battle_v4`` through PettingZoo (extra ``phalanx[magent2]``); red learns."""

    task: ClassVar[str] = "battle"

    map_size: int = 45
    """Side of the square map (MAgent2 places about ``map_size**2 * 0.04`` agents per team)."""
    max_cycles: int = 300
    """Steps before truncation."""
    minimap_mode: bool = False
    """MAgent2's minimap planes (7 more observation channels)."""
    parallel: bool = False
    """Run the ``num_envs`` copies in worker processes instead of one after the other."""
    extra: dict[str, Any] = field(default_factory=dict)
    """More keyword arguments for ``battle_v4.parallel_env`` (reward arguments...)."""

    def __post_init__(self) -> None:
        _positive(self, "map_size", "max_cycles")

    @property
    def episode_limit(self) -> int:
        return self.max_cycles

    def build(self, *, num_envs: int, device: torch.device | str, seed: int) -> EnvBase:
        from phalanx.envs.wrappers import make_magent2_battle

        return make_magent2_battle(
            map_size=self.map_size,
            num_envs=num_envs,
            max_cycles=self.max_cycles,
            minimap_mode=self.minimap_mode,
            parallel=self.parallel,
            device=device,
            seed=seed,
            **dict(self.extra),
        )


@dataclass
class VmasConfig(EnvConfig):
    """A VMAS scenario with discrete actions, through torchrl's ``VmasEnv``."""

    scenario: str = "navigation"
    """VMAS scenario name."""
    n_agents: int | None = 4
    """Agents (``None`` = the scenario's default)."""
    max_steps: int = 100
    """Steps before truncation."""
    extra: dict[str, Any] = field(default_factory=dict)
    """More scenario keyword arguments."""

    def __post_init__(self) -> None:
        _positive(self, "n_agents", "max_steps")

    def build(self, *, num_envs: int, device: torch.device | str, seed: int) -> EnvBase:
        from phalanx.envs.wrappers import make_vmas

        kwargs = dict(self.extra)
        if self.n_agents is not None:
            kwargs["n_agents"] = self.n_agents
        return make_vmas(
            scenario=self.scenario,
            num_envs=num_envs,
            device=device,
            seed=seed,
            max_steps=self.max_steps,
            **kwargs,
        )


@dataclass
class PettingZooConfig(EnvConfig):
    """Any PettingZoo parallel env, by import path ``"module:callable"``."""

    env_path: str = "phalanx.envs.pettingzoo_api:battle_parallel_env"
    """``"module:callable"`` returning a ``ParallelEnv`` (default: our BattleEnv through
    PettingZoo; e.g. ``magent2.environments.adversarial_pursuit_v4:parallel_env``)."""
    max_steps: int = 100
    """Most steps per episode (evaluation bound; pass the env's own limit in ``extra``)."""
    channels_first: bool | None = False
    """Turn image observations ``H x W x C`` into ``C x H x W`` (what the Q-networks read;
    the default env already gives ``C x H x W``); ``null``: decide per group (square ``H x W x C``
    images are permuted; channel-first images and vectors are left as they are)."""
    parallel: bool = False
    """Run the ``num_envs`` copies in worker processes instead of one after the other."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Keyword arguments for the callable (none by default: the default env's own defaults);
    set them with ``env.extra={key: value}`` or ``+env.extra.key=value``."""

    def __post_init__(self) -> None:
        if ":" not in self.env_path:
            raise ValueError(
                f"env.env_path must read 'module:callable', got {self.env_path!r} "
                "(PettingZooConfig)."
            )
        _positive(self, "max_steps")

    def build(self, *, num_envs: int, device: torch.device | str, seed: int) -> EnvBase:
        from phalanx.envs.wrappers import make_pettingzoo

        return make_pettingzoo(
            env_path=self.env_path,
            num_envs=num_envs,
            channels_first=self.channels_first,
            parallel=self.parallel,
            device=device,
            seed=seed,
            **dict(self.extra),
        )


#: Hydra ``env`` name -> config class (``configs/env/<name>.yaml`` holds its values).
ENVS: dict[str, type[EnvConfig]] = {
    "formation": FormationConfig,
    "battle": BattleConfig,
    "magent2_battle": MAgent2BattleConfig,
    "vmas": VmasConfig,
    "pettingzoo": PettingZooConfig,
}
