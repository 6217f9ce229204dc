"""Discrete MADDPG (thesis ch. 5 baseline; Lowe et al. 2017) on torchrl's ``DDPGLoss``
(:func:`phalanx.losses.make_maddpg_loss`).

Per team: Gumbel-softmax actors (:class:`~phalanx.modules.GumbelSoftmaxActor`, per-agent or
shared) that act on their own views, and one centralized critic
(:class:`~phalanx.modules.CentralCritic`) that reads the whole team's views, features and
one-hot actions and writes every agent's ``Q_i``. One optimizer step:

- critic: ``Q_i(o, a)`` of the stored joint action against the TD(0) target
  ``r_i + gamma (1 - d_i) Q'_i(o', mu'(o'))`` of the target critic and target actors (MSE);
- actors: ``-Q_i(o, mu(o))``, every agent's action a straight-through Gumbel-softmax sample of
  its actor (one-hot forward, relaxed gradient), the critic's parameters detached, plus
  ``logit_penalty * mean(logits ** 2)`` (the original MADDPG code's regularizer: it keeps the
  softmax from saturating, where the straight-through gradient vanishes);
- both masked to the agents active at ``t``; targets by soft (Polyak) updates every
  ``target_update_interval`` steps.

As in BenchMARL's MADDPG on ``DDPGLoss``, the actor loss replaces the actions of all teammates
by their current actors' samples (the paper keeps the other agents' stored actions for agent
``i``'s update); in a cooperative team each actor's gradient then also carries its effect on
its teammates' values.

Exploration: actions sampled from ``softmax(logits)`` (Gumbel noise) and, on top, uniform random
actions with probability epsilon (the chapter-5 schedule, linear 0.5 -> 0.01). Evaluation:
each agent's argmax.

The critic's input grows with the team (``n * C`` planes, ``n * (F + A)`` features): measured
sizes and the largest team this machine trains are in ``docs/baselines.md``. Evaluation needs no
critic, so it runs on any team size.

Metrics of :meth:`MADDPGLearner.update`: ``train/td_loss`` (critic loss), ``train/actor_loss``,
``train/logit_penalty``, ``train/td_error`` (mean |delta| of active agents), ``train/q_mean``
(mean ``Q_i`` of the stored actions, active agents), ``train/grad_norm`` (critic),
``train/actor_grad_norm``, ``train/epsilon``, ``train/beta`` (prioritized memory),
``train/buffer_size``, ``train/updates``, ``train/replay_ratio``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import torch
from tensordict import TensorDictBase
from torchrl.envs import EnvBase
from torchrl.objectives import DDPGLoss, SoftUpdate

from phalanx.algorithms.base import (
    Algorithm,
    AlgorithmConfig,
    SequenceReplay,
    check_n_step,
    check_sequence_options,
    group_dims,
    history_frames,
    register,
)
from phalanx.collectors.buffer import BufferConfig
from phalanx.collectors.schedules import ExplorationConfig
from phalanx.collectors.transitions import team_sequences, team_transitions
from phalanx.losses.maddpg import make_maddpg_loss
from phalanx.modules.maddpg import (
    CentralCritic,
    GumbelSoftmaxActor,
    PooledCritic,
    PooledHeadsCritic,
    SequenceActor,
    make_gumbel_policy,
    straight_through_gumbel,
    with_team_context,
)
from phalanx.modules.qnet import EXTRA_AGENTS, TRUNKS
from phalanx.modules.recurrent import STATE_KEY

#: values of ``algo.actor_objective`` and ``algo.critic``.
ACTOR_OBJECTIVES = ("own", "team")
CRITICS = ("joint", "pooled", "pooled_heads")


class MADDPGLearner(Algorithm):
    """Discrete MADDPG for one group (module docstring for the algorithm), on a memory of team
    transitions (``[M]``, ``(group, key)`` ``[M, n, ...]``). Besides :class:`Algorithm`'s, reads
    ``actor_lr``, ``critic_lr``, ``tau`` (soft target update rate), ``logit_penalty`` (weight of
    ``mean(logits ** 2)`` of the active agents in the actor loss) and ``gamma`` from ``config``;
    soft target updates every ``target_update_interval`` optimizer steps."""

    team_memory = True

    def __init__(
        self,
        *,
        config: MADDPGConfig,
        env: EnvBase,
        group: str,
        actor: GumbelSoftmaxActor,
        critic: CentralCritic,
        seed: int = 0,
        device: torch.device | str = "cpu",
    ) -> None:
        if not 0.0 < config.tau <= 1.0:
            raise ValueError(f"tau must be in (0, 1], got {config.tau}.")
        if config.logit_penalty < 0:
            raise ValueError(f"logit_penalty must be >= 0, got {config.logit_penalty}.")
        self.logit_penalty = float(config.logit_penalty)
        self.target_update_interval = config.target_update_interval
        if config.critic_warmup < 0 or config.actor_update_interval < 1:
            raise ValueError(
                f"need critic_warmup >= 0 and actor_update_interval >= 1, got "
                f"{config.critic_warmup} and {config.actor_update_interval}."
            )
        if config.actor_objective not in ACTOR_OBJECTIVES:
            raise ValueError(
                f"maddpg actor_objective must be one of {ACTOR_OBJECTIVES}, got "
                f"{config.actor_objective!r}."
            )
        self.actor, self.critic = actor, critic
        self.n_actor_updates = 0
        super().__init__(config=config, env=env, group=group, seed=seed, device=device)

    def _make_actors(self, env: EnvBase):
        explore = make_gumbel_policy(
            actor=self.actor, env=env, group=self.group, explore=True, epsilon=self.epsilon(0)
        )
        greedy = make_gumbel_policy(
            actor=self.actor,
            env=env,
            group=self.group,
            explore=False,
            epsilon=self.eval_epsilon or None,
        )
        return explore, greedy

    def _make_loss(self, env: EnvBase) -> DDPGLoss:
        return make_maddpg_loss(self.actor, self.critic, group=self.group, gamma=self.config.gamma)

    def _make_target_updater(self) -> SoftUpdate:
        return SoftUpdate(self.loss, tau=self.config.tau)

    def _make_optimizer(self) -> torch.optim.Optimizer:
        actors = list(self.loss.actor_network_params.values(True, True))
        critic = list(self.loss.value_network_params.values(True, True))
        groups = [
            {"params": actors, "lr": self.config.actor_lr},
            {"params": critic, "lr": self.config.critic_lr},
        ]
        return torch.optim.Adam(groups, fused=self._fused)

    def extend(self, batch: TensorDictBase) -> None:
        self._store(
            team_transitions(batch, self.group, n_step=self.config.n_step, gamma=self.config.gamma)
        )

    def _minibatch(self) -> TensorDictBase:
        return self._with_actions(self.buffer.sample().to(self.device))

    def _with_actions(self, sample: TensorDictBase) -> TensorDictBase:
        """``sample`` with the one-hot stored actions and, if prioritized, the importance
        weights expanded to the actions' ``[batch, ..., n]`` (the loss is per agent)."""
        action = sample.get((self.group, "action"))
        one_hot = torch.nn.functional.one_hot(action, self.actor.n_actions)
        sample.set((self.group, "action_onehot"), one_hot.float())
        if "priority_weight" in sample:
            weight = sample.get("priority_weight")
            weight = weight.reshape(*weight.shape, *[1] * (action.ndim - weight.ndim))
            sample.set("group_priority_weight", weight.expand_as(action).contiguous())
        return sample

    def _actor_logits(self, sample: TensorDictBase) -> torch.Tensor:
        """The actors' logits on the sample's views ``[B, n, A]``."""
        group = sample.get(self.group)
        return self.actor.logits(group.get("observation"), group.get("features"))

    def _one_agent(self, mask: torch.Tensor) -> torch.Tensor:
        """``[B, n]`` bool: one active agent per row, drawn uniformly (none where none is)."""
        scores = torch.where(mask, torch.rand(mask.shape, device=mask.device), -1.0)
        chosen = torch.nn.functional.one_hot(scores.argmax(-1), mask.shape[-1]).bool()
        return chosen & mask

    def _actor_loss(self, sample: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor]:
        """``(-Q, logits)``: the actors' objective through the critic (its parameters
        detached) and the actors' logits ``[B, n, A]`` (``[B, L, n, A]`` on sequences).

        ``actor_objective=own`` (Lowe et al. 2017): in each row one active agent ``i`` acts by
        its actor's straight-through Gumbel sample, the others keep their stored actions, and
        only ``Q_i`` is maximized, so each actor's gradient is its own action's effect on its
        own value. ``team``: every agent acts by its actor and every active agent's ``Q_j``
        is maximized (each actor's gradient then sums its effect on all teammates' values)."""
        group = sample.get(self.group)
        observation, features = group.get("observation"), group.get("features")
        mask = group.get("mask")
        logits = self._actor_logits(sample)
        acted = straight_through_gumbel(logits, self.actor.temperature)
        if self.config.actor_objective == "own":
            scored = self._one_agent(mask)
            acted = torch.where(scored.unsqueeze(-1), acted, group.get("action_onehot"))
        else:
            scored = mask
        with self.loss._cached_detached_value_params.to_module(self.loss.value_network):
            value = self.critic(observation, features, acted).squeeze(-1)
        weight = sample.get("group_priority_weight", None)
        value = value if weight is None else value * weight
        return -value[scored].mean(), logits

    def _optimizer_step(self) -> dict[str, float]:
        sample = self._minibatch()
        loss_value, metadata = self.loss.loss_value(sample)
        update_actor = self.n_updates >= self.config.critic_warmup and (
            self.n_updates % self.config.actor_update_interval == 0
        )
        mask = sample.get((self.group, "mask"))
        total = loss_value
        metrics = {}
        if update_actor:
            loss_actor, logits = self._actor_loss(sample)
            active = logits[mask]
            penalty = active.pow(2).mean()
            total = total + loss_actor + self.logit_penalty * penalty
            probabilities = active.detach().softmax(-1)
            entropy = -(probabilities * probabilities.clamp_min(1e-12).log()).sum(-1)
            metrics = {
                "train/actor_loss": float(loss_actor.detach()),
                "train/logit_penalty": float(penalty.detach()),
                "train/entropy": float(entropy.mean()),
            }
        self.optimizer.zero_grad()
        total.backward()
        actor_norm = self._clip(self.loss.actor_network_params.values(True, True))
        critic_norm = self._clip(self.loss.value_network_params.values(True, True))
        self.optimizer.step()
        self.n_updates += 1
        self.n_actor_updates += int(update_actor)
        if self.n_updates % self.target_update_interval == 0:
            self.target_updater.step()
        weight = mask.to(metadata["pred_value"].dtype)
        td_error = sample.get((self.group, "td_error")).reshape(mask.shape).sqrt()
        per_transition = (td_error * weight).sum(-1) / weight.sum(-1).clamp_min(1)
        self._update_priorities(sample, per_transition)
        pred_value = metadata["pred_value"].reshape(mask.shape)[mask]
        target_value = metadata["target_value"].reshape(mask.shape)[mask]
        return {
            "train/td_loss": float(loss_value.detach()),
            **metrics,
            "train/td_error": float(td_error[mask].mean()),
            "train/q_mean": float(pred_value.detach().mean()),
            "train/q_target_mean": float(target_value.mean()),
            "train/grad_norm": float(critic_norm),
            "train/actor_grad_norm": float(actor_norm),
            "train/actor_updates": float(self.n_actor_updates),
        }

    def state_dict(self, replay: bool = True) -> dict[str, Any]:
        return {**super().state_dict(replay), "n_actor_updates": self.n_actor_updates}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        super().load_state_dict(state_dict)
        self.n_actor_updates = int(state_dict.get("n_actor_updates", self.n_updates))


class SequenceMADDPGLearner(SequenceReplay, MADDPGLearner):
    """MADDPG whose actors have a GRU state that lasts the episode (``recurrent=true`` and
    ``sequence_length=L > 0``): sequence replay of team transitions, DRQN/R2D2-style.

    The collector carries each agent's actor state ``(group, "rnn_state")`` from step to step
    (:class:`~phalanx.modules.StatefulQModule`, reset where ``is_init``); the memory stores the
    team's steps as sequences of ``L`` (:func:`~phalanx.collectors.team_sequences`) with every
    agent's state before the first. A minibatch is ``batch_size`` sequences ``[B, L]``: the
    actors unroll from the stored states (:class:`~phalanx.modules.maddpg.SequenceActor`), the
    first ``burn_in`` steps only warm them (no loss, no gradient), and ``DDPGLoss`` trains the
    critic on the other steps (each step's target actions read its own next view through the
    target actors' state after the step); the actor loss is MADDPG's on every trained step.
    The critic reads each step as before (no state). A sequence's priority is R2D2's
    ``0.9 max + 0.1 mean`` of its steps' mean ``|delta|``. The replay ratio counts the trained
    steps (``L - burn_in`` per sequence, ``n`` agents each).
    """

    def __init__(self, *, config: MADDPGConfig, **kwargs) -> None:
        self.length, self.burn_in = config.sequence_length, config.burn_in
        super().__init__(config=config, **kwargs)

    def _make_loss(self, env: EnvBase) -> DDPGLoss:
        self.sequence_actor = SequenceActor(self.actor, group=self.group, burn_in=self.burn_in)
        return make_maddpg_loss(
            self.sequence_actor, self.critic, group=self.group, gamma=self.config.gamma
        )

    @property
    def agent_samples_per_update(self) -> int:
        return self._samples_per_step() * self.group_size * (self.length - self.burn_in)

    def extend(self, batch: TensorDictBase) -> None:
        self._store(team_sequences(batch, self.group, length=self.length, state_key=STATE_KEY))

    def _minibatch(self) -> TensorDictBase:
        """``[batch, L]`` team steps, each sequence's start states, index and importance weight
        spread over its steps, the burn-in steps masked out, the context for the target."""
        steps = self._steps(self.buffer.sample().to(self.device))
        mask = steps.get((self.group, "mask"))
        steps.set((self.group, "mask"), mask & self._trained_steps.unsqueeze(-1))
        return with_team_context(self._with_actions(steps), self.group)

    def _actor_logits(self, sample: TensorDictBase) -> torch.Tensor:
        return self.sequence_actor.logits(sample)

    def _update_priorities(self, sample: TensorDictBase, td_error: torch.Tensor) -> None:
        """A sequence's priority from its steps' ``|delta|`` ``[B, L]`` (steps with an active,
        trained agent)."""
        if not self.prioritized:
            return
        priority = self.sequence_priority(td_error, sample.get((self.group, "mask")).any(-1))
        index = sample.get("index")[:, 0].cpu()
        self.buffer.update_priority(index, priority.detach().cpu())


@register
@dataclass
class MADDPGConfig(AlgorithmConfig):
    """Discrete MADDPG (ch. 5 baseline): Gumbel-softmax actors on each agent's own view, one
    centralized critic per team over the team's views, features and actions, ``DDPGLoss`` with
    target actors and critic (soft updates). Chapter-5 values where they apply (gamma 0.9,
    batch 128, memory 1e6, epsilon 0.5 -> 0.01, actor lr 1e-4); critic lr 1e-3 (DDPG,
    Lillicrap et al. 2015), tau 0.01 and the logits penalty 1e-3 (MADDPG, Lowe et al. 2017),
    which the thesis does not give."""

    name: ClassVar[str] = "maddpg"

    share_actor_params: bool = False
    """One actor for all agents (``true``) or one per agent (``false``: MADDPG's own actors,
    stacked and vmapped)."""
    extra_agents: str = "modulo"
    """Per-agent actors on a larger team (evaluation): agent ``i`` uses actor ``i mod n``
    (``modulo``) or, beyond the trained agents, the agents' mean actor (``mean``)."""
    trunk: str = "mlp"
    """Actors' trunk: ``mlp`` (flattened view, as ch. 5's nets) or ``cnn``."""
    recurrent: bool = False
    """Actors with a GRU (``hidden_sizes[0]`` units) unrolled over the frames of the view
    history (``env.history=true``, ``env.history_frames``), oldest first, from a zero state, as
    the DQN family's ``recurrent=true``; the critic reads the stacked frames as before. With
    ``sequence_length > 0``, a GRU whose state lasts the episode instead."""
    sequence_length: int = 0
    """With ``recurrent=true``: ``0`` unrolls the actors' GRU over the view history only
    (above); ``L > 0`` keeps each actor's GRU state from step to step through the episode
    (reset at ``is_init``) and replays sequences of ``L`` team steps from the states stored at
    their start (:class:`SequenceMADDPGLearner`); the collector's steps per sub-env must be a
    multiple of ``L``."""
    burn_in: int = 0
    """Steps at the start of each replayed sequence that only warm the actors' state (no loss,
    no gradient); below ``sequence_length``."""
    critic: str = "joint"
    """``joint``: one network over the ``n * C`` stacked planes and every agent's features and
    action (:class:`~phalanx.modules.CentralCritic`, the thesis's joint input; built for the
    trained team size); ``pooled``: one encoder per agent's own view, features and action,
    pooled over the team (:class:`~phalanx.modules.maddpg.PooledCritic`: aligned views, any
    team size); ``pooled_heads``: the pooled layout with one output per own action, selected
    by the action (:class:`~phalanx.modules.maddpg.PooledHeadsCritic`)."""
    critic_trunk: str = "cnn"
    """Critic's trunk: ``cnn`` or ``mlp`` (over the stacked planes, or over each agent's view)."""
    hidden_sizes: list[int] = field(default_factory=lambda: [256, 256])
    """Widths of the fully connected layers (actors and critic)."""
    channels: list[int] = field(default_factory=lambda: [32, 32])
    """Convolution channels (``cnn`` trunks)."""
    temperature: float = 1.0
    """Gumbel-softmax temperature of the relaxed action in the loss."""
    actor_lr: float = 1e-4
    """Adam learning rate of the actors."""
    critic_lr: float = 1e-3
    """Adam learning rate of the critic."""
    gamma: float = 0.9
    """Discount factor."""
    n_step: int = 1
    """Steps of reward summed before the critic's bootstrap (``n``-step returns discounted by
    ``gamma``, the team's window as the DQN family's ``joint`` mode; 1 = the one-step target
    of MADDPG); not with sequence replay."""
    tau: float = 0.01
    """Soft target update rate."""
    logit_penalty: float = 1e-3
    """Weight of ``mean(logits ** 2)`` in the actor loss (the MADDPG code's regularizer, 1e-3)."""
    actor_objective: str = "own"
    """``own``: each actor maximizes its own ``Q_i`` through its own action, the teammates'
    stored actions held (Lowe et al. 2017); ``team``: every actor acts and every ``Q_j`` is
    maximized (as BenchMARL's MADDPG on ``DDPGLoss``)."""
    critic_warmup: int = 0
    """Optimizer steps of the critic alone before the actors' updates start."""
    actor_update_interval: int = 1
    """Optimizer steps between actor updates (delayed policy updates, as TD3)."""
    target_update_interval: int = 1
    """Optimizer steps between soft target updates."""
    updates_per_batch: int = 1
    """Optimizer steps per collector batch."""
    learning_starts: int = 1_000
    """Team transitions in memory before the first optimizer step (a stored sequence of ``L``
    team steps counts ``L``)."""
    max_grad_norm: float = 10.0
    """Gradient-norm clip of the actors and of the critic (<= 0: none)."""
    buffer: BufferConfig = field(default_factory=lambda: BufferConfig(kind="uniform"))
    """Replay memory of team transitions (MADDPG samples uniformly)."""
    exploration: ExplorationConfig = field(
        default_factory=lambda: ExplorationConfig(kind="linear", values=[0.5, 0.01])
    )
    """Epsilon of the uniform random actions added to the Gumbel sampling."""

    def _check(self) -> None:
        for key, value in (("trunk", self.trunk), ("critic_trunk", self.critic_trunk)):
            if value not in TRUNKS:
                raise ValueError(f"maddpg {key} must be one of {TRUNKS}, got {value!r}.")
        if self.critic not in CRITICS:
            raise ValueError(f"maddpg critic must be one of {CRITICS}, got {self.critic!r}.")
        if self.extra_agents not in EXTRA_AGENTS:
            raise ValueError(
                f"maddpg extra_agents must be one of {EXTRA_AGENTS}, got {self.extra_agents!r}."
            )
        check_sequence_options("maddpg", self.recurrent, self.sequence_length, self.burn_in)
        check_n_step("maddpg", self.n_step, self.stateful, self.sequence_length)

    @property
    def stateful(self) -> bool:
        """Actors with a GRU state that lasts the episode (sequence replay)."""
        return self.recurrent and self.sequence_length > 0

    def check_env(self, env: EnvBase) -> None:
        self._check()
        self._frames(env)

    def _frames(self, env: EnvBase) -> int:
        frames = history_frames(env)
        if self.recurrent and not self.stateful and frames < 2:
            raise ValueError(
                f"maddpg recurrent=true unrolls the actors over the view history, but the env "
                f"emits {frames} frame per view: set env.history=true (env.history_frames >= 2), "
                "or algo.sequence_length > 0 for a state that lasts the episode."
            )
        return frames

    def build(
        self, *, env: EnvBase, group: str, device: torch.device | str = "cpu", seed: int = 0
    ) -> MADDPGLearner:
        """The learner of ``group`` (actors and critic initialised from ``seed``)."""
        self._check()
        dims = group_dims(env, group)
        frames = self._frames(env)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            actor = GumbelSoftmaxActor(
                **dims,
                share_params=self.share_actor_params,
                temperature=self.temperature,
                trunk=self.trunk,
                hidden_sizes=self.hidden_sizes,
                channels=self.channels,
                extra_agents=self.extra_agents,
                frames=frames,
                recurrent=self.recurrent,
                stateful=self.stateful,
                device=device,
            )
            critic_class = {
                "joint": CentralCritic,
                "pooled": PooledCritic,
                "pooled_heads": PooledHeadsCritic,
            }[self.critic]
            sizes = (
                dims
                if self.critic == "joint"
                else {k: v for k, v in dims.items() if k != "n_agents"}
            )
            critic = critic_class(
                **sizes,
                trunk=self.critic_trunk,
                hidden_sizes=self.hidden_sizes,
                channels=self.channels,
                device=device,
            )
        learner_class = SequenceMADDPGLearner if self.stateful else MADDPGLearner
        return learner_class(
            config=self, env=env, group=group, actor=actor, critic=critic, seed=seed, device=device
        )
