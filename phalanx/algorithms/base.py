"""What every algorithm shares: the registry, the config base, and :class:`Algorithm`.

An algorithm is a ``@dataclass`` config (``configs/algo/<name>.yaml`` holds its values) that
builds one :class:`GroupLearner` per group. The training loop drives a learner per iteration:
``policy(explore=True)`` inside the collector, ``extend(batch)`` with the collector batch,
``update(frames_seen)`` (optimizer steps, target refresh, epsilon and beta schedules), and logs
the returned ``train/...`` metrics; ``state_dict()``/``load_state_dict()`` hold everything an
exact resume needs (networks, target, optimizer, replay memory with priorities, counters, the
sampling generator). The global torch RNG (epsilon-greedy draws, env resets) is the loop's.

:class:`Algorithm` owns what every learning algorithm has: the checks, the epsilon and beta
schedules, the replay memory and its generator, the optimizer and target updater, the update
loop, gradient clipping, priority updates and the checkpoint state. A subclass supplies its
actors (``_make_actors``), its loss (``_make_loss``), how a collector batch becomes
transitions (``extend``) and one optimizer step (``_optimizer_step``).

:func:`register` adds a config class to :data:`ALGOS` under its ``name``; every module of
:mod:`phalanx.algorithms` is imported with the package, so a new algorithm is one module, one
YAML file and its test.
"""

from __future__ import annotations

import abc
from typing import Any, ClassVar

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase, TensorDictSequential
from torch import nn
from torchrl.data import Categorical, TensorDictReplayBuffer
from torchrl.envs import EnvBase, TransformedEnv

from phalanx.modules.recurrent import STATE_KEY

#: name -> config class of every algorithm (Hydra group ``algo``); filled by :func:`register`.
ALGOS: dict[str, type] = {}
#: key of the replay memory in an :class:`Algorithm`'s state dict.
REPLAY_STATE_KEY = "buffer"


def register(config_class: type) -> type:
    """Class decorator: add an algorithm config to :data:`ALGOS` under its ``name``."""
    name = config_class.name
    if name in ALGOS and ALGOS[name] is not config_class:
        raise ValueError(f"algorithm {name!r} is registered twice.")
    ALGOS[name] = config_class
    return config_class


def unwrapped(env: EnvBase) -> EnvBase:
    """The base env below torchrl transforms (``TransformedEnv.base_env``). Only transformed
    envs are unwrapped: a batched env (``ParallelEnv``) answers any attribute, ``base_env``
    included, from its workers."""
    while isinstance(env, TransformedEnv):
        env = env.base_env
    return env


def history_frames(env: EnvBase) -> int:
    """Frames per view the env emits: ``env.history_frames`` with ``env.history=true``, else 1
    (a batched env, which answers from its workers, counts as 1)."""
    frames = getattr(unwrapped(env), "n_frames", 1)
    return frames if isinstance(frames, int) else 1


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


def _rows(data: Any, rows: int, change) -> Any:
    """A storage state ``data`` (a flat mapping of tensors whose ``_metadata`` holds the batch
    sizes, as ``TensorDict.state_dict`` writes it) with ``change`` applied to each tensor and
    the batch sizes set to ``rows``."""
    changed = type(data)((key, change(value)) for key, value in data.items())
    metadata = getattr(data, "_metadata", None)
    if metadata is not None:
        changed._metadata = type(metadata)(
            (prefix, {**entry, "batch_size": torch.Size([rows, *entry["batch_size"][1:]])})
            for prefix, entry in metadata.items()
        )
    return changed


def _first_rows(data: Any) -> int | None:
    return next((value.shape[0] for value in data.values() if value.dim()), None)


def filled_part(buffer_state: dict[str, Any]) -> dict[str, Any]:
    """A replay buffer's state dict with only the filled rows of its storage (a memory not yet
    full holds its transitions in rows ``[0, len)``; the rest is preallocated space)."""
    storage = buffer_state.get("_storage", {})
    data, length = storage.get("_storage"), storage.get("_len", 0)
    if data is None or isinstance(data, torch.Tensor) or (_first_rows(data) or 0) <= length:
        return buffer_state
    trimmed = _rows(data, length, lambda tensor: tensor[:length].clone())
    return {**buffer_state, "_storage": {**storage, "_storage": trimmed}}


def with_capacity(buffer_state: dict[str, Any], capacity: int) -> dict[str, Any]:
    """:func:`filled_part`'s state with its storage grown back to ``capacity`` rows (zeros)."""
    storage = buffer_state.get("_storage", {})
    data = storage.get("_storage")
    if data is None or isinstance(data, torch.Tensor) or (_first_rows(data) or 0) >= capacity:
        return buffer_state

    def grow(tensor: torch.Tensor) -> torch.Tensor:
        missing = capacity - tensor.shape[0]
        return torch.cat([tensor, tensor.new_zeros((missing, *tensor.shape[1:]))])

    return {**buffer_state, "_storage": {**storage, "_storage": _rows(data, capacity, grow)}}


class AlgorithmConfig:
    """Base of every algorithm config: its registry ``name``, what envs it supports, and
    ``build(env=..., group=..., device=..., seed=...) -> GroupLearner``."""

    name: ClassVar[str]

    def supports_env(self, env: EnvBase) -> bool:
        """Views, features and discrete actions in every group (override to narrow it)."""
        return supports_q_learning(env)

    def check_env(self, env: EnvBase) -> None:
        """Raise one clear ``ValueError`` where these options cannot run on ``env``."""

    def build(
        self, *, env: EnvBase, group: str, device: torch.device | str = "cpu", seed: int = 0
    ) -> GroupLearner:
        raise NotImplementedError


class GroupLearner(abc.ABC):
    """One group's policy and (optionally) its training state."""

    group: str
    trains: bool

    @abc.abstractmethod
    def policy(self, explore: bool) -> TensorDictModuleBase:
        """A module reading the group's observation and writing ``(group, "action")``."""

    def eval_policy(self, env: EnvBase) -> TensorDictModuleBase:
        """The policy that evaluations play on ``env``: the greedy one (CTDT: its decentralized
        test phase)."""
        return self.policy(explore=False)

    @abc.abstractmethod
    def extend(self, batch: TensorDictBase) -> None:
        """Store a collector batch (``[B, T]`` with ``next``) in the replay memory."""

    @abc.abstractmethod
    def update(self, frames_seen: int) -> dict[str, float]:
        """Train on the memory after ``frames_seen`` env frames; returns ``train/...`` metrics."""

    def check_batch(self, steps: int) -> None:
        """Raise one clear ``ValueError`` where collector batches of ``steps`` steps per sub-env
        cannot be stored (a sequence memory needs whole sequences); any batch, by default."""
        return None

    @abc.abstractmethod
    def clear_memory(self) -> None:
        """Empty the replay memory (Algorithm 1, line 35: at each episode end, as an option)."""

    @abc.abstractmethod
    def state_dict(self, replay: bool = True) -> dict[str, Any]:
        """Everything needed to resume exactly; ``replay=False`` leaves the replay memory
        (``REPLAY_STATE_KEY``) out without copying it."""

    @abc.abstractmethod
    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        """Restore :meth:`state_dict`."""


class FixedPolicyLearner(GroupLearner):
    """A policy that learns nothing (``random``, ``greedy``, ``scripted``): ``trains=False``."""

    trains = False

    def __init__(self, *, group: str, module: TensorDictModuleBase) -> None:
        self.group = group
        self.module = module

    def policy(self, explore: bool) -> TensorDictModuleBase:
        return self.module

    def extend(self, batch: TensorDictBase) -> None:
        return None

    def update(self, frames_seen: int) -> dict[str, float]:
        return {}

    def clear_memory(self) -> None:
        return None

    def state_dict(self, replay: bool = True) -> dict[str, Any]:
        """The bot's random generators (the bots keep one per device in ``_generators``)."""
        generators = getattr(self.module, "_generators", {})
        return {"generators": {str(device): g.get_state() for device, g in generators.items()}}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        generators = getattr(self.module, "_generators", None)
        if generators is None:
            return
        for device, state in state_dict.get("generators", {}).items():
            generator = self.module._generator(torch.device(device))
            generator.set_state(state)


class Algorithm(GroupLearner):
    """A learning algorithm for one group (module docstring for what it owns).

    Reads from ``config``: ``updates_per_batch``, ``learning_starts``, ``max_grad_norm``,
    ``target_update_interval``, ``buffer`` (:class:`~phalanx.collectors.BufferConfig`) and
    ``exploration`` (:class:`~phalanx.collectors.ExplorationConfig`). ``seed`` seeds the
    memory's sampling generator; ``device`` is where networks live and minibatches go (the
    replay memory stays in CPU memory or a memmap file, so GPU memory does not bound it).
    """

    trains = True
    loss: nn.Module
    explore_actor: TensorDictSequential
    greedy_actor: TensorDictSequential

    def __init__(
        self,
        *,
        config: Any,
        env: EnvBase,
        group: str,
        seed: int = 0,
        device: torch.device | str = "cpu",
    ) -> None:
        if config.target_update_interval < 1 or config.updates_per_batch < 0:
            raise ValueError(
                f"need target_update_interval >= 1 and updates_per_batch >= 0, got "
                f"{config.target_update_interval} and {config.updates_per_batch}."
            )
        self.config, self.group, self.device = config, group, torch.device(device)
        self.group_size = len(env.group_map[group])
        self.epsilon = config.exploration.build()
        self.eval_epsilon = config.exploration.eval_epsilon
        self.buffer_config = config.buffer
        self.beta = config.buffer.beta_schedule()
        self.updates_per_batch = config.updates_per_batch
        self.learning_starts = config.learning_starts
        self.max_grad_norm = config.max_grad_norm
        self.explore_actor, self.greedy_actor = self._make_actors(env)
        self.loss = self._make_loss(env)
        self.target_updater = self._make_target_updater()
        self.optimizer = self._make_optimizer()
        self.generator = torch.Generator().manual_seed(int(seed))
        self.buffer: TensorDictReplayBuffer = config.buffer.build(
            device="cpu", generator=self.generator, batch_size=self._samples_per_step()
        )
        self.n_updates = 0

    @abc.abstractmethod
    def _make_actors(self, env: EnvBase) -> tuple[TensorDictSequential, TensorDictSequential]:
        """The exploring actor (its last module holds ``eps``) and the evaluation actor."""

    @abc.abstractmethod
    def _make_loss(self, env: EnvBase) -> nn.Module:
        """The torchrl loss module (its parameters are what the optimizer trains)."""

    @abc.abstractmethod
    def _make_target_updater(self) -> Any:
        """The torchrl target-network updater of the loss (``None``: no target network)."""

    @abc.abstractmethod
    def _optimizer_step(self) -> dict[str, float]:
        """One minibatch: loss, gradient step, target and priority updates; its metrics."""

    def _make_optimizer(self) -> torch.optim.Optimizer:
        """Adam over the loss's parameters at ``config.lr``."""
        return torch.optim.Adam(self.loss.parameters(), lr=self.config.lr, fused=self._fused)

    @property
    def _fused(self) -> bool:
        return self.device.type in ("cpu", "cuda")

    def _samples_per_step(self) -> int:
        """Stored transitions drawn per optimizer step."""
        return self.buffer_config.batch_size

    #: agents' transitions in one stored transition (a team transition holds the whole group's)
    team_memory = False

    #: transitions in one stored item (a sequence of ``L`` steps holds ``L``):
    #: ``learning_starts`` counts transitions, not stored sequences
    steps_per_stored = 1

    @property
    def agent_samples_per_update(self) -> int:
        """Agent transitions drawn per optimizer step (a team transition counts its agents)."""
        return self._samples_per_step() * (self.group_size if self.team_memory else 1)

    def replay_ratio(self, frames_seen: int) -> float:
        """Agent transitions drawn so far per agent transition collected (``frames_seen`` env
        steps of the whole group): how often each collected transition is replayed on average,
        the quantity a fair comparison holds equal."""
        sampled = self.n_updates * self.agent_samples_per_update
        return sampled / max(frames_seen * self.group_size, 1)

    @property
    def prioritized(self) -> bool:
        return self.buffer_config.kind == "prioritized"

    def policy(self, explore: bool) -> TensorDictModuleBase:
        return self.explore_actor if explore else self.greedy_actor

    def clear_memory(self) -> None:
        self.buffer.empty()

    def update(self, frames_seen: int) -> dict[str, float]:
        epsilon = self.epsilon(frames_seen)
        self.explore_actor[-1].eps.fill_(epsilon)
        metrics = {"train/epsilon": epsilon, "train/buffer_size": float(len(self.buffer))}
        if self.prioritized:
            metrics["train/beta"] = self.beta(frames_seen)
            self.buffer.sampler.beta = metrics["train/beta"]
        if len(self.buffer) * self.steps_per_stored >= max(self.learning_starts, 1):
            for _ in range(self.updates_per_batch):
                metrics.update(self._optimizer_step())
        metrics["train/updates"] = float(self.n_updates)
        metrics["train/replay_ratio"] = self.replay_ratio(frames_seen)
        return metrics

    def _store(self, transitions: TensorDictBase) -> None:
        if transitions.numel():
            self.buffer.extend(transitions.to("cpu"))

    def _clip(self, parameters) -> torch.Tensor:
        """Clip the gradient norm of ``parameters`` to ``max_grad_norm`` (``<= 0``: none)."""
        limit = self.max_grad_norm if self.max_grad_norm > 0 else float("inf")
        return torch.nn.utils.clip_grad_norm_(list(parameters), limit)

    def _update_priorities(self, sample: TensorDictBase, td_error: torch.Tensor) -> None:
        """New priorities ``|delta|`` per stored transition of ``sample`` (prioritized memory)."""
        if self.prioritized:
            index = sample.get("index").reshape(-1).cpu()
            self.buffer.update_priority(index, td_error.detach().reshape(-1).cpu())

    def state_dict(self, replay: bool = True) -> dict[str, Any]:
        state = {
            "loss": self.loss.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "n_updates": self.n_updates,
            "epsilon": self.explore_actor[-1].eps.clone(),
            "generator": self.generator.get_state(),
        }
        if replay:
            state[REPLAY_STATE_KEY] = filled_part(self.buffer.state_dict())
        if self.target_updater is not None:
            state["target_updater"] = self.target_updater.state_dict()
        return state

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        self.loss.load_state_dict(state_dict["loss"])
        self.optimizer.load_state_dict(state_dict["optimizer"])
        if REPLAY_STATE_KEY in state_dict:  # absent with train.final_replay=false: stays empty
            replay = with_capacity(state_dict[REPLAY_STATE_KEY], self.buffer_config.capacity)
            self.buffer.load_state_dict(replay)
        self.n_updates = int(state_dict["n_updates"])
        self.explore_actor[-1].eps.copy_(state_dict["epsilon"])
        self.generator.set_state(state_dict["generator"])
        if self.target_updater is not None and "target_updater" in state_dict:
            self.target_updater.load_state_dict(state_dict["target_updater"])


def check_sequence_options(name: str, recurrent: bool, sequence_length: int, burn_in: int) -> None:
    """One clear ``ValueError`` for sequence-replay options that cannot run (``sequence_length``
    without ``recurrent``, a negative one, a ``burn_in`` outside ``[0, sequence_length)``)."""
    if sequence_length < 0 or (sequence_length and not recurrent):
        raise ValueError(
            f"{name} sequence_length must be 0, or positive with recurrent=true; got "
            f"sequence_length={sequence_length}, recurrent={recurrent}."
        )
    if sequence_length and not 0 <= burn_in < sequence_length:
        raise ValueError(
            f"{name} burn_in must be in [0, sequence_length={sequence_length}), got {burn_in}."
        )


def check_n_step(name: str, n_step: int, stateful: bool = False, sequence_length: int = 0) -> None:
    """One clear ``ValueError`` for an ``n_step`` that cannot run (not a positive integer, or
    above 1 with ``stateful`` sequence replay that carries one-step rewards: MADDPG's team
    sequences)."""
    if not isinstance(n_step, int) or isinstance(n_step, bool) or n_step < 1:
        raise ValueError(f"{name} n_step must be a positive integer, got {n_step!r}.")
    if n_step > 1 and stateful:
        raise ValueError(
            f"{name} n_step > 1 needs one-step replay, got sequence_length={sequence_length}: "
            "set algo.n_step=1 for sequence replay."
        )


class SequenceReplay:
    """What the learners that store and replay sequences of ``length`` steps share (DRQN/R2D2
    sequence replay: :class:`~phalanx.algorithms.dqn.SequenceQLearner`,
    :class:`~phalanx.algorithms.maddpg.SequenceMADDPGLearner`)."""

    #: R2D2's weight of a sequence's largest |delta| in its priority (the rest: the mean).
    PRIORITY_MAX_WEIGHT = 0.9

    length: int
    burn_in: int

    #: what a stored sequence holds once, not per step: spread over its steps when sampled
    PER_SEQUENCE_KEYS = (STATE_KEY, "index", "priority_weight")

    @property
    def steps_per_stored(self) -> int:
        return self.length

    def _steps(self, stored: TensorDictBase, drop: tuple[str, ...] = ()) -> TensorDictBase:
        """The steps ``[*stored.shape, L]`` of sampled sequences ``stored``, each sequence's
        :data:`PER_SEQUENCE_KEYS` spread over its steps, its ``drop`` keys left out."""
        steps = stored.exclude(*self.PER_SEQUENCE_KEYS, *drop)
        steps.batch_size = (*stored.shape, self.length)
        for key in self.PER_SEQUENCE_KEYS:
            if key in stored:
                value = stored.get(key).unsqueeze(stored.ndim)
                steps.set(key, value.expand(*steps.shape, *value.shape[stored.ndim + 1 :]))
        return steps

    @property
    def _trained_steps(self) -> torch.Tensor:
        """``[L]`` bool: the steps of a sequence after its burn-in."""
        return torch.arange(self.length, device=self.device) >= self.burn_in

    def check_batch(self, steps: int) -> None:
        if steps % self.length:
            raise ValueError(
                f"algo.sequence_length={self.length} must divide the collector's {steps} steps "
                "per sub-env (collector.frames_per_batch / collector.num_envs, by default the "
                "episode length)."
            )

    def sequence_priority(self, error: torch.Tensor, trained: torch.Tensor) -> torch.Tensor:
        """A sequence's priority from its steps' ``|delta|`` ``[..., L]``: R2D2's
        ``0.9 max + 0.1 mean`` over the ``trained`` steps."""
        error = torch.where(trained, error, torch.zeros_like(error))
        mean = error.sum(-1) / trained.sum(-1).clamp_min(1)
        weight = self.PRIORITY_MAX_WEIGHT
        return weight * error.amax(-1) + (1 - weight) * mean
