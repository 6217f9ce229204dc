"""The DQN family (thesis chapters 2-4): ``dqn``, ``ddqn``, ``dueling_dqn``, ``dueling_ddqn``.

One network per team, ``shared`` (one net on each agent's own view: parameter sharing) or
``joint`` (chapter 3's "tensorized" input: the team's views stacked as channels, every agent's
Q-values out), on torchrl's :class:`~torchrl.objectives.DQNLoss` (Huber loss, Adam, hard target
update every tau steps; ``double_dqn`` picks eq. 3.4's target; ``dueling`` the head of eq.
2.14). Chapters 3-4 give no learning rate or discount: 1e-4 and 0.99 here.

Metrics of :meth:`QLearner.update`: ``train/td_loss`` (Huber loss of the last minibatch),
``train/td_error`` (mean |delta|), ``train/q_mean`` (mean Q of the taken actions, on the first
16 rows of the minibatch), ``train/grad_norm``, ``train/epsilon``, ``train/beta`` (prioritized
memories), ``train/buffer_size``, ``train/updates`` (optimizer steps so far),
``train/replay_ratio`` (agent transitions drawn per agent transition collected).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase, TensorDictSequential
from torch import nn
from torchrl.envs import EnvBase
from torchrl.modules import QValueModule
from torchrl.objectives import DQNLoss, HardUpdate

from phalanx.algorithms.base import (
    Algorithm,
    AlgorithmConfig,
    GroupLearner,
    SequenceReplay,
    check_n_step,
    check_sequence_options,
    group_dims,
    history_frames,
    register,
)
from phalanx.collectors.buffer import BufferConfig
from phalanx.collectors.schedules import ExplorationConfig
from phalanx.collectors.transitions import agent_sequences, agent_transitions, team_transitions
from phalanx.losses.dqn import agent_value_network, make_dqn_loss
from phalanx.losses.targets import AgentMeanHardUpdate
from phalanx.modules.actor import make_q_actor
from phalanx.modules.qnet import TRUNKS, MultiAgentQNet
from phalanx.modules.recurrent import (
    STATE_KEY,
    StatefulMultiAgentQNet,
    StatefulQModule,
    with_context,
)

#: rows of each minibatch on which ``train/q_mean`` is measured (it costs a forward pass).
Q_PROBE_ROWS = 16


class QLearner(Algorithm):
    """The DQN family for one group on a memory of agent transitions (shared and per-agent
    nets: one row per agent and step). Per-agent nets (``share_params=False``) sample
    ``batch_size`` transitions for each agent (one ``[batch, n_agents]`` sample per step, column
    ``i`` agent ``i``'s minibatch) and train against the agents' mean
    (:class:`~phalanx.losses.AgentMeanHardUpdate`); the others against torchrl's
    :class:`~torchrl.objectives.HardUpdate`. ``delay_value=False`` in a subclass bootstraps
    from the online network itself (no target network)."""

    delay_value: ClassVar[bool] = True

    def __init__(
        self,
        *,
        config: DQNConfig,
        env: EnvBase,
        group: str,
        net: MultiAgentQNet,
        seed: int = 0,
        device: torch.device | str = "cpu",
    ) -> None:
        self.net = net
        self.per_agent = not net.share_params
        super().__init__(config=config, env=env, group=group, seed=seed, device=device)

    def _value_module(self) -> TensorDictModuleBase | None:
        """The module writing the group's Q-values (``None``: the net on the group's views)."""
        return None

    def _make_actors(self, env: EnvBase):
        common = {"env": env, "group": self.group}
        explore = make_q_actor(
            net=self.net, **common, epsilon=self.epsilon(0), value_module=self._value_module()
        )
        greedy = make_q_actor(
            net=self.config.test_net(self.net),
            **common,
            epsilon=self.eval_epsilon or None,
            always_explore=True,
            value_module=self._value_module(),
        )
        return explore, greedy

    def _make_loss(self, env: EnvBase) -> DQNLoss:
        return make_dqn_loss(
            agent_value_network(self.net),
            double_dqn=self.config.double_dqn,
            gamma=self.config.gamma,
            delay_value=self.delay_value,
        )

    def _make_target_updater(self) -> HardUpdate | None:
        """torchrl's HardUpdate counts ``interval + 1`` steps between copies: ask for tau - 1."""
        if not self.delay_value:
            return None
        interval = self.config.target_update_interval - 1
        if self.per_agent:
            updater = AgentMeanHardUpdate(
                self.loss,
                value_network_update_interval=interval,
                consensus=self.config.target_consensus(),
            )
        else:
            updater = HardUpdate(self.loss, value_network_update_interval=interval)
        if not updater.initialized:
            updater.init_()
        if self.per_agent:
            updater.refresh()
        return updater

    def _samples_per_step(self) -> int:
        return self.buffer_config.batch_size * (self.net.n_agents if self.per_agent else 1)

    def extend(self, batch: TensorDictBase) -> None:
        self._store(
            agent_transitions(batch, self.group, n_step=self.config.n_step, gamma=self.config.gamma)
        )

    def _sample(self) -> TensorDictBase:
        """``[batch]``, or ``[batch, n_agents]`` for per-agent nets."""
        sample = self.buffer.sample()
        if self.per_agent:
            sample = sample.reshape(self.buffer_config.batch_size, self.net.n_agents)
        return sample.to(self.device)

    def _optimizer_step(self) -> dict[str, float]:
        sample = self._sample()
        loss = self.loss(sample)["loss"]
        self.optimizer.zero_grad()
        loss.backward()
        grad_norm = self._clip(self.loss.parameters())
        self.optimizer.step()
        if self.target_updater is not None:
            self.target_updater.step()
        self.n_updates += 1
        td_error = self._abs_td_error(sample)
        self._update_priorities(sample, td_error)
        return {
            "train/td_loss": float(loss.detach()),
            "train/td_error": float(td_error.mean()),
            "train/q_mean": self._q_mean(sample[:Q_PROBE_ROWS]),
            "train/grad_norm": float(grad_norm),
        }

    def _abs_td_error(self, sample: TensorDictBase) -> torch.Tensor:
        """``|delta|`` per stored transition (DQNLoss writes ``delta ** 2``)."""
        return sample.get("td_error").squeeze(-1).sqrt()

    @torch.no_grad()
    def _q_mean(self, sample: TensorDictBase) -> float:
        """Mean Q of the taken actions over some rows of the minibatch (a cheap probe)."""
        q_values = self.net(sample.get("observation"), sample.get("features"))
        return float(q_values.gather(-1, sample.get("action").unsqueeze(-1)).mean())


class TeamQLearner(QLearner):
    """The DQN family on a memory of team transitions with a per-agent mask (joint nets:
    ``mode=joint``, CTDT, the centralized baseline)."""

    team_memory = True

    def _make_loss(self, env: EnvBase) -> DQNLoss:
        return make_dqn_loss(
            make_q_actor(net=self.net, env=env, group=self.group),
            double_dqn=self.config.double_dqn,
            gamma=self.config.gamma,
            group=self.group,
            delay_value=self.delay_value,
        )

    def extend(self, batch: TensorDictBase) -> None:
        self._store(
            team_transitions(batch, self.group, n_step=self.config.n_step, gamma=self.config.gamma)
        )

    def _sample(self) -> TensorDictBase:
        """``[batch]`` team transitions, the importance weights expanded to the team."""
        sample = super()._sample()
        if "priority_weight" in sample:
            weight = sample.get("priority_weight")[:, None]
            sample.set("group_priority_weight", weight.expand_as(sample.get((self.group, "mask"))))
        return sample

    def _abs_td_error(self, sample: TensorDictBase) -> torch.Tensor:
        """Mean ``|delta|`` of the team's active agents per stored transition."""
        error = sample.get((self.group, "td_error")).squeeze(-1).sqrt()
        mask = sample.get((self.group, "mask")).to(error.dtype)
        return (error * mask).sum(-1) / mask.sum(-1).clamp_min(1)

    @torch.no_grad()
    def _q_mean(self, sample: TensorDictBase) -> float:
        group = sample.get(self.group)
        q_values = self.net(group.get("observation"), group.get("features"))
        chosen = q_values.gather(-1, group.get("action").unsqueeze(-1)).squeeze(-1)
        return float(chosen[group.get("mask")].mean())


class SequenceQLearner(SequenceReplay, QLearner):
    """The DQN family with a GRU whose state lasts the episode (``recurrent=true`` and
    ``sequence_length=L > 0``): sequence replay of agent steps.

    Each agent's steps are stored as sequences of ``L``
    (:func:`~phalanx.collectors.agent_sequences`) with the GRU state the actor had before the
    first, in the same central memory; a
    minibatch is ``batch_size`` sequences (per agent, for per-agent nets). The GRU restarts
    from the stored state, the first ``burn_in`` steps only warm it, and torchrl's
    :class:`~torchrl.objectives.DQNLoss` trains on the other steps where the agent was active
    (a per-step mask); each step's target reads its own next observation through the GRU
    state after the step (:class:`~phalanx.modules.StatefulQModule`), or with ``n_step > 1``
    the next observation and state of the last step of its window, which stops at the
    sequence's end. A sequence's priority is
    R2D2's mix of its steps' ``|delta|``: ``0.9 max + 0.1 mean``. The replay ratio counts the
    trained steps (``L - burn_in`` per sequence).
    """

    def __init__(
        self, *, config: DQNConfig, net: StatefulMultiAgentQNet, group: str, **kwargs
    ) -> None:
        self.length, self.burn_in = config.sequence_length, config.burn_in
        self.delay_value = config.learner_class.delay_value  # dqn_no_target: no target net
        self.core = StatefulQModule(net, group=group, burn_in=config.burn_in)
        super().__init__(config=config, net=net, group=group, **kwargs)

    def _value_module(self) -> StatefulQModule:
        return self.core

    def _make_loss(self, env: EnvBase) -> DQNLoss:
        value_network = TensorDictSequential(
            self._value_module(),
            QValueModule(action_value_key="action_value", action_space="categorical"),
        )
        loss = make_dqn_loss(
            value_network,
            double_dqn=self.config.double_dqn,
            gamma=self.config.gamma,
            delay_value=self.delay_value,
        )
        loss.loss_mask_key = "mask"
        return loss

    @property
    def agent_samples_per_update(self) -> int:
        return self._samples_per_step() * (self.length - self.burn_in)

    def extend(self, batch: TensorDictBase) -> None:
        sequences = agent_sequences(
            batch,
            self.group,
            length=self.length,
            state_key=STATE_KEY,
            n_step=self.config.n_step,
            gamma=self.config.gamma,
        )
        self._store(sequences)

    def _sample(self) -> TensorDictBase:
        """``[batch, L]`` (``[batch, n_agents, L]`` for per-agent nets) steps, each sequence's
        stored state, index and importance weight spread over its steps."""
        stored = self.buffer.sample()
        if self.per_agent:
            stored = stored.reshape(self.buffer_config.batch_size, self.net.n_agents)
        steps = self._steps(stored.to(self.device), drop=("agent_index",))
        steps.set("mask", steps.get("mask") & self._trained_steps)
        return with_context(steps)

    def _abs_td_error(self, sample: TensorDictBase) -> torch.Tensor:
        """A sequence's priority: ``0.9 max + 0.1 mean`` of its trained steps' ``|delta|``."""
        error = sample.get("td_error").squeeze(-1).sqrt()
        return self.sequence_priority(error, sample.get("mask"))

    def _update_priorities(self, sample: TensorDictBase, td_error: torch.Tensor) -> None:
        if self.prioritized:
            index = sample.get("index")[..., 0].reshape(-1).cpu()
            self.buffer.update_priority(index, td_error.detach().reshape(-1).cpu())

    @torch.no_grad()
    def _q_mean(self, sample: TensorDictBase) -> float:
        """Mean Q of the taken actions on the trained steps of the first sequence (of each
        agent): a sequence costs an unroll."""
        sample = sample[:1]
        q_values = self._value_module()(sample.clone(False)).get("action_value")
        chosen = q_values.gather(-1, sample.get("action").unsqueeze(-1)).squeeze(-1)
        return float(chosen[sample.get("mask")].mean())


def seeded_net(seed: int, net_class: type = MultiAgentQNet, **kwargs) -> MultiAgentQNet:
    """A ``net_class`` (:class:`MultiAgentQNet`) initialised from ``seed`` (the global RNG left
    as it was)."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        return net_class(**kwargs)


@register
@dataclass
class DQNConfig(AlgorithmConfig):
    """DQN (thesis ch. 2-3) for one team, ``shared`` or ``joint`` network."""

    name: ClassVar[str] = "dqn"
    MODES: ClassVar[tuple[str, ...]] = ("shared", "joint")
    learner_class: ClassVar[type[QLearner]] = QLearner
    #: the learner of ``mode=joint`` (team transitions)
    joint_learner_class: ClassVar[type[QLearner]] = TeamQLearner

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
    sequence_length: int = 0
    """With ``recurrent=true``: ``0`` unrolls the GRU over the view history only (above);
    ``L > 0`` keeps the GRU's state through the whole episode (in the tensordict, reset where
    ``is_init``) and replays sequences of ``L`` steps of one agent from the state stored at
    their start (DRQN/R2D2 sequence replay, :class:`SequenceQLearner`); the collector's steps
    per sub-env must be a multiple of ``L``. ``shared`` and ``per_agent`` modes."""
    burn_in: int = 0
    """Steps at the start of each replayed sequence that only warm the GRU's state (no loss,
    no gradient); below ``sequence_length``."""
    lr: float = 1e-4
    """Adam learning rate."""
    gamma: float = 0.99
    """Discount factor."""
    n_step: int = 1
    """Steps of reward summed before the bootstrap (``n``-step returns, discounted by
    ``gamma``; 1 = the one-step target of the thesis). Each agent's window stops at its own
    end (episode end, commit or death) and at the collector batch's end (with sequence
    replay, at the replayed sequence's end); in ``joint`` mode the window is the team's (one
    joint next observation), and an agent that ends inside it stops earning there."""
    target_update_interval: int = 10_000
    """tau: optimizer steps between hard target updates."""
    updates_per_batch: int = 1
    """Optimizer steps per collector batch."""
    learning_starts: int = 1_000
    """Transitions in memory before the first optimizer step (a stored sequence of ``L`` steps
    counts ``L``)."""
    max_grad_norm: float = 10.0
    """Gradient-norm clip (<= 0: none)."""
    buffer: BufferConfig = field(default_factory=lambda: BufferConfig(kind="uniform"))
    """Replay memory (Algorithm 1 samples uniformly)."""
    exploration: ExplorationConfig = field(default_factory=ExplorationConfig)
    """Epsilon-greedy schedule (figure 3.4: piecewise linear 1 -> 0.01)."""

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
        check_sequence_options(self.name, self.recurrent, self.sequence_length, self.burn_in)
        check_n_step(self.name, self.n_step)

    @property
    def stateful(self) -> bool:
        """A GRU whose state lasts the episode (sequence replay)."""
        return self.recurrent and self.sequence_length > 0

    def check_env(self, env: EnvBase) -> None:
        self._check()
        self._frames(env)

    def _frames(self, env: EnvBase) -> int:
        frames = history_frames(env)
        if self.recurrent and not self.stateful and frames < 2:
            raise ValueError(
                f"{self.name} recurrent=true unrolls over the view history, but the env emits "
                f"{frames} frame per view: set env.history=true (env.history_frames >= 2), or "
                "algo.sequence_length > 0 for a state that lasts the episode."
            )
        return frames

    def _net_options(self) -> dict[str, Any]:
        """How the team's agents share the network: one shared net, or one joint net."""
        return {"share_params": True, "centralized": self.mode == "joint"}

    def test_net(self, net: MultiAgentQNet) -> nn.Module:
        """The network the greedy (evaluation) policy acts with: the trained one."""
        return net

    def target_consensus(self) -> float:
        """Share of the way each per-agent network moves to the agents' mean at every target
        update (0: none)."""
        return 0.0

    def make_net(self, env: EnvBase, group: str, device, seed: int) -> MultiAgentQNet:
        """The team's network, initialised from ``seed``."""
        if self.stateful:
            options = {k: v for k, v in self._net_options().items() if k != "centralized"}
            return seeded_net(
                seed,
                StatefulMultiAgentQNet,
                **group_dims(env, group),
                **options,
                trunk=self.trunk,
                hidden_sizes=self.hidden_sizes,
                channels=self.channels,
                dueling=self.dueling,
                device=device,
            )
        return seeded_net(
            seed,
            **group_dims(env, group),
            **self._net_options(),
            trunk=self.trunk,
            hidden_sizes=self.hidden_sizes,
            channels=self.channels,
            dueling=self.dueling,
            frames=self._frames(env),
            recurrent=self.recurrent,
            device=device,
        )

    def build(
        self, *, env: EnvBase, group: str, device: torch.device | str = "cpu", seed: int = 0
    ) -> GroupLearner:
        """The learner of ``group`` (networks initialised from ``seed``)."""
        self._check()
        net = self.make_net(env, group, device, seed)
        learner_class = self.joint_learner_class if self.mode == "joint" else self.learner_class
        if self.stateful:
            learner_class = SequenceQLearner
        return learner_class(config=self, env=env, group=group, net=net, seed=seed, device=device)


@register
@dataclass
class DDQNConfig(DQNConfig):
    """Double DQN (eq. 3.4)."""

    name: ClassVar[str] = "ddqn"
    double_dqn: bool = True


@register
@dataclass
class DuelingDQNConfig(DQNConfig):
    """Dueling DQN (eq. 2.14)."""

    name: ClassVar[str] = "dueling_dqn"
    dueling: bool = True


@register
@dataclass
class DuelingDDQNConfig(DQNConfig):
    """Dueling double DQN (the thesis's best battle learner, ch. 4)."""

    name: ClassVar[str] = "dueling_ddqn"
    double_dqn: bool = True
    dueling: bool = True


__all__ = [
    "DDQNConfig",
    "DQNConfig",
    "DuelingDDQNConfig",
    "DuelingDQNConfig",
    "ExplorationConfig",
    "QLearner",
    "SequenceQLearner",
    "TeamQLearner",
    "seeded_net",
]
