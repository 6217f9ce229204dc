"""Algorithm configs (Hydra group ``algo``): each ``@dataclass`` builds a :class:`GroupLearner`.

Defaults follow the thesis where it gives them: chapters 3-4 (Huber loss, Adam, hard target
update every tau steps, piecewise-linear epsilon 1 -> 0.01, proportional prioritized replay for
CTDT) and chapter 5 for MAPF-DQN (lr 1e-4, gamma 0.9, batch 128, target every 10,000 steps,
epsilon linear 0.5 -> 0.01, memory 1e6). Chapters 3-4 give no learning rate or discount: we use
1e-4 and 0.99 there. The ``quick`` CPU preset overrides sizes and intervals.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field
from typing import Any, ClassVar

import torch
from phalanx.collectors.buffer import BufferConfig
from phalanx.collectors.schedules import ExplorationConfig
from phalanx.losses.ctdt import decentralized_actor
from phalanx.losses.learner import FixedPolicyLearner, GroupLearner, QLearner
from phalanx.modules.qnet import TRUNKS, MultiAgentQNet
from phalanx.modules.random_policy import RandomGroupPolicy
from tensordict.nn import TensorDictSequential
from torchrl.data import Categorical
from torchrl.envs import EnvBase


def group_dims(env: EnvBase, group: str) -> dict[str, int]:
    """``n_agents``, ``in_channels``, ``view_size``, ``n_features``, ``n_actions`` of a group
    (a vector observation ``[B, n, D]`` counts as ``D`` channels of 1x1 views)."""
    if group not in env.group_map:
        raise ValueError(f"group {group!r} is not in the env's groups {list(env.group_map)}.")
    observation = env.full_observation_spec[group, "observation"].shape[len(env.batch_size) :]
    if len(observation) == 2:
        n_agents, channels, height, width = *observation, 1, 1
    else:
        n_agents, channels, height, width = observation
    if height != width:
        raise ValueError(f"views must be square, got {height}x{width} for group {group!r}.")
    return {
        "n_agents": n_agents,
        "in_channels": channels,
        "view_size": height,
        "n_features": env.full_observation_spec[group, "features"].shape[-1],
        "n_actions": env.full_action_spec[group, "action"].space.n,
    }


def supports_q_learning(env: EnvBase) -> bool:
    """Every group has views ``[.., n, C, S, S]`` or vectors ``[.., n, D]``, features and one
    discrete action per agent."""
    for group in env.group_map:
        observation = env.full_observation_spec.get(group, None)
        action = env.full_action_spec.get((group, "action"), None)
        if observation is None or not isinstance(action, Categorical):
            return False
        keys = observation.keys()
        if "observation" not in keys or "features" not in keys:
            return False
        if len(observation["observation"].shape) - len(env.batch_size) not in (2, 4):
            return False
    return True


def _seeded_net(seed: int, **kwargs) -> MultiAgentQNet:
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        return MultiAgentQNet(**kwargs)


@dataclass
class DQNConfig:
    """DQN (thesis ch. 2-3) for one team, ``shared`` or ``joint`` network."""

    name: ClassVar[str] = "dqn"
    MODES: ClassVar[tuple[str, ...]] = ("shared", "joint")

    mode: str = "shared"
    """``shared``: one net on each agent's own view (parameter sharing); ``joint``: the team's
    views stacked as channels, every agent's Q-values out (thesis ch. 3 "tensorized")."""
    trunk: str = "mlp"
    """``mlp`` (flattened view) or ``cnn`` (3x3 convolutions, stride 1, padding 1)."""
    hidden_sizes: list[int] = field(default_factory=lambda: [256, 256])
    """Widths of the fully connected layers."""
    channels: list[int] = field(default_factory=lambda: [32, 32])
    """Convolution channels (``cnn`` trunk)."""
    double_dqn: bool = False
    """Double-DQN target: argmax by the online net, value by the target net (eq. 3.4)."""
    dueling: bool = False
    """Dueling head V + A - mean A (eq. 2.14)."""
    recurrent: bool = False
    """A GRU (``hidden_sizes[0]`` units) unrolled over the frames of the view history
    (``env.history=true``, ``env.history_frames``), oldest first, from a zero state: DRQN's
    random updates, with the window each transition carries as its sequence. ``shared`` and
    ``per_agent`` modes."""
    lr: float = 1e-4
    """Adam learning rate."""
    gamma: float = 0.99
    """Discount factor."""
    target_update_interval: int = 10_000
    """tau: optimizer steps between hard target updates."""
    updates_per_batch: int = 1
    """Optimizer steps per collector batch."""
    learning_starts: int = 1_000
    """Transitions in memory before the first optimizer step."""
    max_grad_norm: float = 10.0
    """Gradient-norm clip (<= 0: none)."""
    buffer: BufferConfig = field(default_factory=lambda: BufferConfig(kind="uniform"))
    """Replay memory (Algorithm 1 samples uniformly)."""
    exploration: ExplorationConfig = field(default_factory=ExplorationConfig)
    """Epsilon-greedy schedule (figure 3.4: piecewise linear 1 -> 0.01)."""

    def supports_env(self, env: EnvBase) -> bool:
        """Views, features and discrete actions in every group."""
        return supports_q_learning(env)

    def _check(self) -> None:
        if self.mode not in self.MODES:
            raise ValueError(f"{self.name} mode must be one of {self.MODES}, got {self.mode!r}.")
        if self.trunk not in TRUNKS:
            raise ValueError(f"{self.name} trunk must be one of {TRUNKS}, got {self.trunk!r}.")
        if self.recurrent and self.mode == "joint":
            raise ValueError(
                f"{self.name} recurrent=true unrolls each agent's own frames; it needs mode "
                "shared or per_agent, got mode 'joint'."
            )

    def check_env(self, env: EnvBase) -> None:
        """Raise one clear ``ValueError`` where these options cannot run on ``env``."""
        self._check()
        self._frames(env)

    def _frames(self, env: EnvBase) -> int:
        frames = getattr(_unwrapped(env), "n_frames", 1)
        if self.recurrent and frames < 2:
            raise ValueError(
                f"{self.name} recurrent=true unrolls over the view history, but the env emits "
                f"{frames} frame per view: set env.history=true (env.history_frames >= 2)."
            )
        return frames

    def _net(self, env: EnvBase, group: str, device, seed: int, share_params: bool, **extra):
        return _seeded_net(
            seed,
            **group_dims(env, group),
            **extra,
            share_params=share_params,
            centralized=self.mode == "joint",
            trunk=self.trunk,
            hidden_sizes=self.hidden_sizes,
            channels=self.channels,
            dueling=self.dueling,
            frames=self._frames(env),
            recurrent=self.recurrent,
            device=device,
        )

    def _learner(self, env, group, device, seed, net, layout) -> QLearner:
        return QLearner(
            env=env,
            group=group,
            net=net,
            layout=layout,
            double_dqn=self.double_dqn,
            gamma=self.gamma,
            lr=self.lr,
            target_update_interval=self.target_update_interval,
            updates_per_batch=self.updates_per_batch,
            learning_starts=self.learning_starts,
            max_grad_norm=self.max_grad_norm,
            buffer=self.buffer,
            epsilon=self.exploration.build(),
            eval_epsilon=self.exploration.eval_epsilon,
            empty_view=self.exploration.empty_view,
            seed=seed,
            device=device,
        )

    def build(
        self, *, env: EnvBase, group: str, device: torch.device | str = "cpu", seed: int = 0
    ) -> GroupLearner:
        """The learner of ``group`` (networks initialised from ``seed``)."""
        self._check()
        net = self._net(env, group, device, seed, share_params=True)
        layout = "team" if self.mode == "joint" else "agent"
        return self._learner(env, group, device, seed, net, layout)


@dataclass
class DDQNConfig(DQNConfig):
    """Double DQN (eq. 3.4)."""

    name: ClassVar[str] = "ddqn"
    double_dqn: bool = True


@dataclass
class DuelingDQNConfig(DQNConfig):
    """Dueling DQN (eq. 2.14)."""

    name: ClassVar[str] = "dueling_dqn"
    dueling: bool = True


@dataclass
class DuelingDDQNConfig(DQNConfig):
    """Dueling double DQN (the thesis's best battle learner, ch. 4)."""

    name: ClassVar[str] = "dueling_ddqn"
    double_dqn: bool = True
    dueling: bool = True


@dataclass
class CTDTConfig(DQNConfig):
    """CTDT (thesis ch. 4): a joint per-team CNN over the stacked views (plus features with
    ``a_{t-1}`` and ids; ``o_{t-1}`` via :func:`phalanx.collectors.history_transform`), trained
    with proportional prioritized replay; test phase with :func:`phalanx.modules.decentralize`.
    ``double_dqn``/``dueling`` pick any of the four DQN variants."""

    name: ClassVar[str] = "ctdt"
    MODES: ClassVar[tuple[str, ...]] = ("joint",)

    mode: str = "joint"
    trunk: str = "cnn"
    double_dqn: bool = True
    buffer: BufferConfig = field(default_factory=lambda: BufferConfig(kind="prioritized"))
    finetune_lr: float = 1e-3
    """Adam learning rate of the decentralized head fine-tuning (section 4.4.2)."""
    finetune_steps: int = 200
    """Adam steps of that fine-tuning, on minibatches of the team memory."""

    def test_phase(self, learner: QLearner, *, env: EnvBase) -> TensorDictSequential:
        """The decentralized policy of section 4.4.2 for ``env`` (any team size): see
        :func:`phalanx.losses.decentralized_actor`."""
        return decentralized_actor(learner, env=env, steps=self.finetune_steps, lr=self.finetune_lr)


@dataclass
class MAPFDQNConfig(DQNConfig):
    """MAPF-DQN (thesis ch. 5): one network per agent (stacked, vmapped), one central
    prioritized memory of the team's agent transitions, each agent training on its own
    minibatch, target = the mean of the agents' weights (eq. 5.1) every tau steps, double
    target of eq. 5.2. With more agents than trained, agent ``i`` uses network ``i mod n`` or
    the mean network (``extra_agents``)."""

    name: ClassVar[str] = "mapf_dqn"
    MODES: ClassVar[tuple[str, ...]] = ("per_agent",)

    mode: str = "per_agent"
    double_dqn: bool = True
    gamma: float = 0.9
    buffer: BufferConfig = field(default_factory=lambda: BufferConfig(kind="prioritized"))
    exploration: ExplorationConfig = field(
        default_factory=lambda: ExplorationConfig(kind="linear", values=[0.5, 0.01])
    )
    identical_init: bool = True
    """Every agent's network starts from the same weights (theta^i = theta^- at t = 0, as
    Algorithm 2 line 1), so that their mean (eq. 5.1) is a meaningful network."""
    extra_agents: str = "modulo"
    """Teams larger than trained (evaluation): agent ``i`` uses network ``i mod n``
    (``modulo``) or, beyond the trained agents, the agents' mean network (``mean``)."""

    def build(
        self, *, env: EnvBase, group: str, device: torch.device | str = "cpu", seed: int = 0
    ) -> GroupLearner:
        self._check()
        net = self._net(
            env,
            group,
            device,
            seed,
            share_params=False,
            identical_init=self.identical_init,
            extra_agents=self.extra_agents,
        )
        return self._learner(env, group, device, seed, net, "agent")


@dataclass
class RandomConfig:
    """Uniform random actions (trains nothing)."""

    name: ClassVar[str] = "random"

    def supports_env(self, env: EnvBase) -> bool:
        return all(
            isinstance(env.full_action_spec.get((group, "action"), None), Categorical)
            for group in env.group_map
        )

    def build(
        self, *, env: EnvBase, group: str, device: torch.device | str = "cpu", seed: int = 0
    ) -> GroupLearner:
        return FixedPolicyLearner(group=group, module=RandomGroupPolicy(env=env, group=group))


def _unwrapped(env: EnvBase) -> EnvBase:
    while hasattr(env, "base_env"):
        env = env.base_env
    return env


def _bot(
    policy_class: type, env: EnvBase, group: str, seed: int, **options: Any
) -> FixedPolicyLearner:
    parameters = inspect.signature(policy_class).parameters
    kwargs = {"group": group, **options}
    if "view_radius" in parameters:
        kwargs["view_radius"] = group_dims(env, group)["view_size"] // 2
    if "seed" in parameters:
        kwargs["seed"] = seed
    return FixedPolicyLearner(group=group, module=policy_class(**kwargs))


@dataclass
class GreedyConfig:
    """The formation bot :class:`phalanx.modules.greedy.GreedyFormationPolicy` (trains nothing)."""

    name: ClassVar[str] = "greedy"
    reachable_only: bool = False
    """Walk only to the landmarks a path inside the view leads to (the others count as not
    seen); ``false`` is the bot of DESIGN.md, the yardstick of RESULTS.md."""
    search: bool = False
    """Exploring agents (no reachable free landmark in view) walk the shortest path through
    their memory of the episode to the nearest remembered free landmark or never-seen cell
    (:class:`phalanx.modules.greedy.ViewMemory`, as ``exploration.empty_view=search``); implies
    ``reachable_only``. A reference for what the memory alone gives, not the yardstick."""

    def supports_env(self, env: EnvBase) -> bool:
        """FormationEnv (the bot reads its observation channels)."""
        from phalanx.envs.formation import FormationEnv

        return isinstance(_unwrapped(env), FormationEnv)

    def build(
        self, *, env: EnvBase, group: str, device: torch.device | str = "cpu", seed: int = 0
    ) -> GroupLearner:
        from phalanx.modules.greedy import EmptyViewExplorer, GreedyFormationPolicy, view_memory

        reachable_only = self.reachable_only or self.search
        learner = _bot(GreedyFormationPolicy, env, group, seed, reachable_only=reachable_only)
        if not self.search:
            return learner
        bot = learner.module
        explorer = EmptyViewExplorer(
            bot,
            group=group,
            view_radius=bot.view_radius,
            n_teams=bot.n_teams,
            reachable_only=True,
            memory=view_memory(_unwrapped(env)),
        )
        return FixedPolicyLearner(group=group, module=explorer)


@dataclass
class ScriptedConfig:
    """The battle bot :class:`phalanx.modules.scripted.ScriptedBattlePolicy` (trains nothing)."""

    name: ClassVar[str] = "scripted"

    def supports_env(self, env: EnvBase) -> bool:
        """BattleEnv (the bot reads its observation channels and features)."""
        from phalanx.envs.battle import BattleEnv

        return isinstance(_unwrapped(env), BattleEnv)

    def build(
        self, *, env: EnvBase, group: str, device: torch.device | str = "cpu", seed: int = 0
    ) -> GroupLearner:
        from phalanx.modules.scripted import ScriptedBattlePolicy

        return _bot(ScriptedBattlePolicy, env, group, seed)


ALGOS: dict[str, type] = {
    config.name: config
    for config in (
        DQNConfig,
        DDQNConfig,
        DuelingDQNConfig,
        DuelingDDQNConfig,
        CTDTConfig,
        MAPFDQNConfig,
        RandomConfig,
        GreedyConfig,
        ScriptedConfig,
    )
}
