"""``GroupLearner``: what the training loop drives, one per group (team) of an env.

The loop (``phalanx/``) calls, per iteration: ``policy(explore=True)`` inside the collector,
``extend(batch)`` with the collector batch, ``update(frames_seen)`` (optimizer steps, target
refresh, epsilon and beta schedules) and logs the returned ``train/...`` metrics;
``state_dict()``/``load_state_dict()`` hold everything needed to resume exactly (networks,
target, optimizer, replay memory with priorities, counters, the sampling generator).
The global torch RNG (epsilon-greedy draws, env resets) is the loop's to save.

Metrics of :class:`QLearner.update`: ``train/td_loss`` (Huber loss of the last minibatch),
``train/td_error`` (mean |delta|), ``train/q_mean`` (mean Q of the taken actions, on the
first 16 rows of the minibatch),
``train/grad_norm``, ``train/epsilon``, ``train/beta`` (prioritized memories),
``train/buffer_size``, ``train/updates`` (optimizer steps so far).
"""

from __future__ import annotations

import abc
from typing import Any

import torch
from phalanx.collectors.buffer import BufferConfig
from phalanx.collectors.schedules import PiecewiseLinearSchedule
from phalanx.collectors.transitions import agent_transitions, team_transitions
from phalanx.modules.actor import make_q_actor
from phalanx.modules.greedy import EmptyViewExplorer, view_memory
from phalanx.modules.qnet import MultiAgentQNet
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictModuleBase, TensorDictSequential
from torch import nn
from torchrl.data import TensorDictReplayBuffer
from torchrl.envs import EnvBase
from torchrl.modules import QValueModule
from torchrl.objectives import DQNLoss, HardUpdate

LAYOUTS = ("agent", "team")
#: rows of each minibatch on which ``train/q_mean`` is measured (it costs a forward pass).
Q_PROBE_ROWS = 16


class GroupLearner(abc.ABC):
    """One group's policy and (optionally) its training state."""

    group: str
    trains: bool

    @abc.abstractmethod
    def policy(self, explore: bool) -> TensorDictModuleBase:
        """A module reading the group's observation and writing ``(group, "action")``."""

    @abc.abstractmethod
    def extend(self, batch: TensorDictBase) -> None:
        """Store a collector batch (``[B, T]`` with ``next``) in the replay memory."""

    @abc.abstractmethod
    def update(self, frames_seen: int) -> dict[str, float]:
        """Train on the memory after ``frames_seen`` env frames; returns ``train/...`` metrics."""

    @abc.abstractmethod
    def clear_memory(self) -> None:
        """Empty the replay memory (Algorithm 1, line 35: at each episode end, as an option)."""

    @abc.abstractmethod
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to resume exactly."""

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

    def state_dict(self) -> dict[str, Any]:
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


EMPTY_VIEW = ("policy", "explore", "explore_unreachable", "search")
#: key of the replay memory in a :class:`MemoryLearner`'s state dict.
REPLAY_STATE_KEY = "buffer"


def _empty_view_explorer(
    actor: TensorDictModuleBase, env: EnvBase, group: str, empty_view: str
) -> TensorDictModuleBase:
    """``actor`` wrapped by :class:`EmptyViewExplorer` (``exploration.empty_view=explore``;
    ``explore_unreachable``: landmarks no path inside the view leads to count as not seen;
    ``search``: that, and exploring agents walk their :class:`ViewMemory`'s planned paths)."""
    if empty_view not in EMPTY_VIEW:
        raise ValueError(f"exploration.empty_view must be one of {EMPTY_VIEW}, got {empty_view!r}.")
    if "coverage" not in env.observation_spec:
        raise ValueError(
            f"exploration.empty_view={empty_view} needs a formation env (it reads the "
            "free-landmark plane of the views)."
        )
    return EmptyViewExplorer(
        actor,
        group=group,
        view_radius=env.view_radius,
        n_teams=getattr(env, "n_teams", 1),
        reachable_only=empty_view != "explore",
        memory=view_memory(env) if empty_view == "search" else None,
    )


class AgentMeanHardUpdate(HardUpdate):
    """Hard target update with the mean of the agents' parameters (MAPF-DQN, eq. 5.1).

    Every ``value_network_update_interval + 1`` steps (torchrl's HardUpdate counting) each
    target leaf ``[n_agents, ...]`` is set to the agent-mean of its source, expanded over the
    agent dim, so every agent bootstraps from the same averaged network ``theta^-``.
    """

    def _step(self, p_source, p_target) -> None:
        if self.counter == self.value_network_update_interval:
            p_target.data.copy_(_agent_mean(p_source.data))

    def refresh(self) -> None:
        """Set the target to the agents' mean now."""
        for key, source in self._sources.items():
            self._targets.get(f"target_{key}").data.copy_(_agent_mean(source.data))


def _agent_mean(params):
    def mean(tensor: torch.Tensor) -> torch.Tensor:
        return tensor.mean(0, keepdim=True).expand_as(tensor).clone()

    return params.apply(mean) if isinstance(params, TensorDictBase) else mean(params)


class MemoryLearner(GroupLearner):
    """A learner that owns ``loss``, ``optimizer``, ``buffer`` (replay memory), an exploring
    actor whose last module holds ``eps``, a sampling ``generator`` and ``n_updates``: their
    state is everything an exact resume needs (subclasses add what else they own)."""

    loss: nn.Module
    optimizer: torch.optim.Optimizer
    buffer: TensorDictReplayBuffer
    explore_actor: TensorDictSequential
    greedy_actor: TensorDictSequential
    buffer_config: BufferConfig
    generator: torch.Generator
    n_updates: int
    updates_per_batch: int
    learning_starts: int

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
        if len(self.buffer) >= max(self.learning_starts, 1):
            for _ in range(self.updates_per_batch):
                metrics.update(self._optimizer_step())
        metrics["train/updates"] = float(self.n_updates)
        return metrics

    @abc.abstractmethod
    def _optimizer_step(self) -> dict[str, float]:
        """One minibatch: loss, gradient step, target and priority updates; its metrics."""

    def state_dict(self) -> dict[str, Any]:
        return {
            "loss": self.loss.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            REPLAY_STATE_KEY: self.buffer.state_dict(),
            "n_updates": self.n_updates,
            "epsilon": self.explore_actor[-1].eps.clone(),
            "generator": self.generator.get_state(),
        }

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        self.loss.load_state_dict(state_dict["loss"])
        self.optimizer.load_state_dict(state_dict["optimizer"])
        if REPLAY_STATE_KEY in state_dict:  # absent with train.final_replay=false: stays empty
            self.buffer.load_state_dict(state_dict[REPLAY_STATE_KEY])
        self.n_updates = int(state_dict["n_updates"])
        self.explore_actor[-1].eps.copy_(state_dict["epsilon"])
        self.generator.set_state(state_dict["generator"])


class QLearner(MemoryLearner):
    """The DQN family for one group, on torchrl's :class:`~torchrl.objectives.DQNLoss`.

    Args:
        env: the env (specs give the group's keys and action space).
        group: the group trained.
        net: the team's :class:`MultiAgentQNet`: shared, per-agent or centralized (joint).
        layout: ``"agent"`` (memory of agent transitions: shared and per-agent nets) or
            ``"team"`` (team transitions with a per-agent mask: joint/CTDT nets).
        double_dqn: double-DQN target (eq. 3.4 / 5.2).
        gamma: discount.
        lr: Adam learning rate.
        target_update_interval: tau, optimizer steps between target refreshes.
        updates_per_batch: optimizer steps per :meth:`update` call.
        learning_starts: transitions in memory before the first optimizer step.
        max_grad_norm: gradient-norm clip (``<= 0``: none).
        buffer: the replay memory's config (per-agent nets sample ``batch_size`` transitions
            for each agent: one ``[batch, n_agents]`` sample per step).
        epsilon: schedule ``frames_seen -> epsilon``.
        eval_epsilon: epsilon of ``policy(explore=False)`` (0: greedy).
        empty_view: ``policy``, ``explore`` (formation envs: agents with no free landmark in
            view take the greedy bot's exploring move, :class:`EmptyViewExplorer`) or
            ``explore_unreachable`` (also those whose visible landmarks no in-view path reaches)
            or ``search`` (as ``explore_unreachable``, but they first walk the shortest path
            through their memory of the episode to the nearest remembered free landmark or
            never-seen cell, :class:`ViewMemory`).
        seed: seeds the memory's sampling generator.
        device: where the networks live and minibatches go; the replay memory stays in CPU
            memory (or a memmap file), so its size is not bounded by GPU memory.

    Per-agent nets (``share_params=False``) train with the target set to the agents' mean
    (:class:`AgentMeanHardUpdate`); the others with torchrl's :class:`HardUpdate`.
    """

    trains = True

    def __init__(
        self,
        *,
        env: EnvBase,
        group: str,
        net: MultiAgentQNet,
        layout: str,
        double_dqn: bool,
        gamma: float,
        lr: float,
        target_update_interval: int,
        updates_per_batch: int,
        learning_starts: int,
        max_grad_norm: float,
        buffer: BufferConfig,
        epsilon: PiecewiseLinearSchedule,
        eval_epsilon: float = 0.0,
        empty_view: str = "policy",
        seed: int = 0,
        device: torch.device | str = "cpu",
    ) -> None:
        if layout not in LAYOUTS:
            raise ValueError(f"layout must be one of {LAYOUTS}, got {layout!r}.")
        if target_update_interval < 1 or updates_per_batch < 0:
            raise ValueError(
                f"need target_update_interval >= 1 and updates_per_batch >= 0, got "
                f"{target_update_interval} and {updates_per_batch}."
            )
        self.group, self.net, self.layout = group, net, layout
        self.per_agent = not net.share_params
        self.device = torch.device(device)
        self.epsilon, self.eval_epsilon = epsilon, eval_epsilon
        self.buffer_config = buffer
        self.beta = buffer.beta_schedule()
        self.updates_per_batch, self.learning_starts = updates_per_batch, learning_starts
        self.max_grad_norm = max_grad_norm
        self.explore_actor = make_q_actor(net=net, env=env, group=group, epsilon=epsilon(0))
        self.greedy_actor = make_q_actor(
            net=net, env=env, group=group, epsilon=eval_epsilon or None, always_explore=True
        )
        self.wrapped_policies = {}
        """``explore -> policy`` when ``empty_view`` wraps the actors (which stay as they are:
        the epsilon schedule writes into ``explore_actor``)."""
        if empty_view != "policy":
            self.wrapped_policies = {
                explore: _empty_view_explorer(actor, env, group, empty_view)
                for explore, actor in ((True, self.explore_actor), (False, self.greedy_actor))
            }
        self.loss = self._make_loss(env, double_dqn, gamma)
        self.target_updater = self._make_target_updater(target_update_interval)
        self.optimizer = torch.optim.Adam(
            self.loss.parameters(), lr=lr, fused=self.device.type in ("cpu", "cuda")
        )
        self.generator = torch.Generator().manual_seed(int(seed))
        samples = buffer.batch_size * (net.n_agents if self.per_agent else 1)
        self.buffer = buffer.build(device="cpu", generator=self.generator, batch_size=samples)
        self.n_updates = 0

    def policy(self, explore: bool) -> TensorDictModuleBase:
        if self.wrapped_policies:
            return self.wrapped_policies[explore]
        return super().policy(explore)

    def _make_target_updater(self, target_update_interval: int) -> HardUpdate:
        """torchrl's HardUpdate counts ``interval + 1`` steps between copies: ask for tau - 1."""
        updater_class = AgentMeanHardUpdate if self.per_agent else HardUpdate
        updater = updater_class(self.loss, value_network_update_interval=target_update_interval - 1)
        if not updater.initialized:
            updater.init_()
        if self.per_agent:
            updater.refresh()
        return updater

    def _make_loss(self, env: EnvBase, double_dqn: bool, gamma: float) -> DQNLoss:
        if self.layout == "team":
            value_network = make_q_actor(net=self.net, env=env, group=self.group)
        else:
            value_network = TensorDictSequential(
                TensorDictModule(
                    self.net, in_keys=["observation", "features"], out_keys=["action_value"]
                ),
                QValueModule(action_value_key="action_value", action_space="categorical"),
            )
        loss = DQNLoss(
            value_network,
            loss_function="smooth_l1",
            delay_value=True,
            double_dqn=double_dqn,
            action_space="categorical",
        )
        if self.layout == "team":
            group = self.group
            loss.set_keys(
                action=(group, "action"),
                action_value=(group, "action_value"),
                value=(group, "chosen_action_value"),
                reward=(group, "reward"),
                done=(group, "done"),
                terminated=(group, "terminated"),
                priority=(group, "td_error"),
                priority_weight="group_priority_weight",
            )
            loss.loss_mask_key = (group, "mask")
        else:
            loss.loss_mask_key = None
        loss.make_value_estimator(gamma=gamma)
        return loss

    def extend(self, batch: TensorDictBase) -> None:
        convert = agent_transitions if self.layout == "agent" else team_transitions
        transitions = convert(batch, self.group)
        if transitions.numel():
            self.buffer.extend(transitions.to("cpu"))

    def _sample(self) -> TensorDictBase:
        """``[batch]``, or ``[batch, n_agents]`` for per-agent nets (column i: agent i's own
        minibatch from the shared memory)."""
        sample = self.buffer.sample()
        if self.per_agent:
            sample = sample.reshape(self.buffer_config.batch_size, self.net.n_agents)
        return sample

    def _optimizer_step(self) -> dict[str, float]:
        sample = self._sample().to(self.device)
        if self.layout == "team" and "priority_weight" in sample:
            weight = sample.get("priority_weight")[:, None]
            sample.set("group_priority_weight", weight.expand_as(sample.get((self.group, "mask"))))
        loss = self.loss(sample)["loss"]
        self.optimizer.zero_grad()
        loss.backward()
        grad_norm = torch.nn.utils.clip_grad_norm_(
            self.loss.parameters(),
            self.max_grad_norm if self.max_grad_norm > 0 else float("inf"),
        )
        self.optimizer.step()
        self.target_updater.step()
        self.n_updates += 1
        td_error = self._abs_td_error(sample)
        if self.prioritized:
            index = sample.get("index").reshape(-1).cpu()
            self.buffer.update_priority(index, td_error.reshape(-1).cpu())
        return {
            "train/td_loss": float(loss.detach()),
            "train/td_error": float(td_error.mean()),
            "train/q_mean": self._q_mean(sample),
            "train/grad_norm": float(grad_norm),
        }

    def _abs_td_error(self, sample: TensorDictBase) -> torch.Tensor:
        """``|delta|`` per stored transition (DQNLoss writes ``delta ** 2``)."""
        if self.layout == "agent":
            return sample.get("td_error").squeeze(-1).sqrt()
        error = sample.get((self.group, "td_error")).squeeze(-1).sqrt()
        mask = sample.get((self.group, "mask")).to(error.dtype)
        return (error * mask).sum(-1) / mask.sum(-1).clamp_min(1)

    @torch.no_grad()
    def _q_mean(self, sample: TensorDictBase) -> float:
        """Mean Q of the taken actions over the first rows of the minibatch (a cheap probe)."""
        sample = sample[:Q_PROBE_ROWS]
        if self.layout == "agent":
            q_values = self.net(sample.get("observation"), sample.get("features"))
            chosen = q_values.gather(-1, sample.get("action").unsqueeze(-1))
            return float(chosen.mean())
        group = sample.get(self.group)
        q_values = self.net(group.get("observation"), group.get("features"))
        chosen = q_values.gather(-1, group.get("action").unsqueeze(-1)).squeeze(-1)
        return float(chosen[group.get("mask")].mean())

    def state_dict(self) -> dict[str, Any]:
        return {**super().state_dict(), "target_updater": self.target_updater.state_dict()}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        super().load_state_dict(state_dict)
        self.target_updater.load_state_dict(state_dict["target_updater"])
