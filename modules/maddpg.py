"""Discrete MADDPG's networks (thesis ch. 5 baseline; Lowe et al. 2017): Gumbel-softmax actors
and a centralized critic per team.

- :class:`GumbelSoftmaxActor`: per-agent (stacked, vmapped) or shared networks over each agent's
  own view ``(*B, n, C, S, S)`` and features ``(*B, n, F)``; they write logits
  ``(*B, n, A)``. In the loss the action is a straight-through Gumbel-softmax sample: one-hot
  forward, the gradient of the relaxed sample ``softmax((logits + g) / temperature)`` backward.
  Decentralized execution: each agent acts on its own view, so any team size works (per-agent
  nets: agent ``i`` uses network ``i mod n_trained``, or their mean, as ``extra_agents`` says).
- :class:`CentralCritic`: one joint network per team (the ``joint`` input of
  :class:`~phalanx.modules.qnet.MultiAgentQNet`: the ``n`` views stacked as channels, the
  features and one-hot actions of all agents concatenated) that writes every agent's
  ``Q_i(o_1..o_n, a_1..a_n)`` ``(*B, n, 1)``. Its input grows with the team (``n * C`` planes,
  ``n * (F + A)`` features), so it is built for exactly the trained team size; it is needed only
  in training.
- :func:`make_gumbel_policy`: the torchrl policy (greedy, or Gumbel sampling plus epsilon-random
  actions) that the collectors run.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from phalanx.modules.actor import epsilon_module
from phalanx.modules.centralized import PooledTeamQNet
from phalanx.modules.qnet import MultiAgentQNet, QNet, as_planes
from phalanx.modules.recurrent import (
    STATE_KEY,
    StatefulMultiAgentQNet,
    StatefulQModule,
    context_key,
)
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictModuleBase, TensorDictSequential
from torch import nn
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, exploration_type


def straight_through_gumbel(logits: torch.Tensor, temperature: float = 1.0) -> torch.Tensor:
    """A one-hot sample ``(*, A)`` of ``softmax(logits)`` whose gradient is that of the relaxed
    Gumbel-softmax sample at ``temperature`` (Jang et al. 2017, straight-through estimator)."""
    return nn.functional.gumbel_softmax(logits, tau=temperature, hard=True, dim=-1)


class GumbelSoftmaxActor(nn.Module):
    """The team's actors: ``(*B, n, C, S, S)`` uint8 + ``(*B, n, F)`` -> logits ``(*B, n, A)``.

    Args:
        n_agents: agents the per-agent parameters are built for.
        in_channels, view_size, n_features, n_actions: one agent's view planes, view side,
            feature length and action count.
        share_params: one actor for all agents (``True``) or one per agent (``False``).
        temperature: Gumbel-softmax temperature of :meth:`forward`'s relaxed sample.
        trunk, hidden_sizes, channels: see :class:`~phalanx.modules.qnet.QNet`.
        extra_agents: per-agent actors on a larger team: ``"modulo"`` or ``"mean"`` (see
            :class:`~phalanx.modules.qnet.MultiAgentQNet`).
        frames, recurrent: a GRU over the ``frames`` of the view history (see
            :class:`~phalanx.modules.qnet.QNet`).
        stateful: a GRU whose state lasts the episode instead
            (:class:`~phalanx.modules.StatefulMultiAgentQNet`; ``frames`` and ``recurrent``
            unused): the actors act through :class:`~phalanx.modules.StatefulQModule` and
            train on replayed team sequences (:meth:`sequence_logits`, :class:`SequenceActor`).
        device: where the parameters live.

    :meth:`forward` returns the straight-through one-hot action ``(*B, n, A)`` (what the critic
    reads in the loss); :meth:`logits` the raw logits (stateless actors).
    """

    def __init__(
        self,
        *,
        n_agents: int,
        in_channels: int,
        view_size: int,
        n_features: int,
        n_actions: int,
        share_params: bool,
        temperature: float = 1.0,
        trunk: str = "mlp",
        hidden_sizes: Sequence[int] = (256, 256),
        channels: Sequence[int] = (32, 32),
        extra_agents: str = "modulo",
        frames: int = 1,
        recurrent: bool = False,
        stateful: bool = False,
        device: torch.device | str | None = None,
    ) -> None:
        super().__init__()
        if temperature <= 0:
            raise ValueError(f"temperature must be positive, got {temperature}.")
        self.temperature = float(temperature)
        self.n_actions = n_actions
        self.stateful = stateful
        sizes = {
            "n_agents": n_agents,
            "in_channels": in_channels,
            "view_size": view_size,
            "n_features": n_features,
            "n_actions": n_actions,
            "share_params": share_params,
            "trunk": trunk,
            "hidden_sizes": hidden_sizes,
            "channels": channels,
            "extra_agents": extra_agents,
            "device": device,
        }
        if stateful:
            self.net = StatefulMultiAgentQNet(**sizes)
        else:
            self.net = MultiAgentQNet(
                **sizes, centralized=False, frames=frames, recurrent=recurrent
            )

    def logits(self, observation: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        """Unnormalized log-probabilities ``(*B, n, A)`` (stateless actors)."""
        return self.net(observation, features)

    def sequence_logits(
        self,
        observation: torch.Tensor,
        features: torch.Tensor,
        state: torch.Tensor,
        is_init: torch.Tensor,
        burn_in: int = 0,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Stateful actors over a team sequence: ``observation (*B, L, n, C, S, S)``, ``features
        (*B, L, n, F)``, the agents' states before its first step ``(*B, n, H)`` and ``is_init
        (*B, L)`` -> logits ``(*B, L, n, A)`` and the states after every step ``(*B, L, n, H)``;
        the first ``burn_in`` steps without gradient."""
        lead = features.ndim - 3
        view = as_planes(observation, features, self.net.view_shape)
        fresh = is_init.reshape(features.shape[:-2]).unsqueeze(-1).expand(features.shape[:-1])
        logits, states = self.net.unroll(
            view.movedim(lead + 1, lead),
            features.movedim(lead + 1, lead),
            state,
            fresh.movedim(lead + 1, lead),
            burn_in=burn_in,
            agent_dim=lead,
        )
        return logits.movedim(lead, lead + 1), states.movedim(lead, lead + 1)

    def forward(self, observation: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        return straight_through_gumbel(self.logits(observation, features), self.temperature)


class SequenceActor(TensorDictModuleBase):
    """The stateful actors of ``actor`` in MADDPG's loss, on replayed team sequences ``[*B, L]``
    (group entries ``[*B, L, n]``, :func:`~phalanx.collectors.team_sequences`): writes the
    straight-through one-hot actions ``(group, "action_onehot")`` ``[*B, L, n, A]``.

    On a sequence it unrolls the GRU from the agents' stored start states ``rnn_state``
    (``[*B, L, n, H]``, its first step read), the first ``burn_in`` steps without gradient. On
    the ``next`` entries of a sequence given its own steps as context (:func:`with_team_context`:
    what :class:`~torchrl.objectives.DDPGLoss`'s target reads, with the target actors'
    parameters) it rebuilds the state after each step ``t`` and takes one more GRU step on
    step ``t``'s next observation, so every step's target action reads its true next view.
    """

    def __init__(self, actor: GumbelSoftmaxActor, *, group: str, burn_in: int = 0) -> None:
        super().__init__()
        if not actor.stateful:
            raise ValueError("SequenceActor needs a stateful GumbelSoftmaxActor.")
        self.actor, self.group, self.burn_in = actor, group, int(burn_in)
        views = [(group, "observation"), (group, "features")]
        context = [(group, context_key(k)) for k in ("observation", "features")]
        self.in_keys = [*views, "is_init", STATE_KEY, *context, context_key("is_init")]
        self.out_keys = [(group, "action_onehot")]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        group = tensordict.get(self.group)
        if context_key("observation") in group:
            logits = self._bootstrap(tensordict)
        else:
            logits = self.logits(tensordict)
        onehot = straight_through_gumbel(logits, self.actor.temperature)
        tensordict.set((self.group, "action_onehot"), onehot)
        return tensordict

    def _unroll(self, tensordict: TensorDictBase, prefix: str = "", burn_in: int = 0):
        group = tensordict.get(self.group)
        state = tensordict.get(prefix + STATE_KEY)
        return self.actor.sequence_logits(
            group.get(prefix + "observation"),
            group.get(prefix + "features"),
            state[..., 0, :, :],
            tensordict.get(prefix + "is_init"),
            burn_in=burn_in,
        )

    def logits(self, tensordict: TensorDictBase) -> torch.Tensor:
        """The actors' logits ``[*B, L, n, A]`` on a replayed sequence (burn-in applied)."""
        return self._unroll(tensordict, burn_in=self.burn_in)[0]

    def _bootstrap(self, tensordict: TensorDictBase) -> torch.Tensor:
        _, states = self._unroll(tensordict, prefix="context_")
        group = tensordict.get(self.group)
        return self.actor.net.step(group.get("observation"), group.get("features"), states)[0]


def with_team_context(sequence: TensorDictBase, group: str) -> TensorDictBase:
    """A replayed team sequence with its own views, features, ``is_init`` and start states
    copied (by reference) into its ``next`` entries as ``context_<key>``, which
    :class:`SequenceActor` reads on them."""
    following = sequence.get("next")
    for key in ("observation", "features"):
        following.set((group, context_key(key)), sequence.get((group, key)))
    for key in ("is_init", STATE_KEY):
        following.set(context_key(key), sequence.get(key))
    return sequence


def check_actions(action: torch.Tensor, features: torch.Tensor, n_actions: int) -> None:
    """Raise a ValueError unless ``action`` is ``(*B, n, n_actions)`` beside ``features``
    ``(*B, n, F)``: what a critic reads as the team's one-hot actions."""
    if action.shape[:-1] != features.shape[:-1] or action.shape[-1] != n_actions:
        raise ValueError(
            f"expected one-hot actions (*B, n_agents, {n_actions}) beside features "
            f"{tuple(features.shape)}, got {tuple(action.shape)}."
        )


class _ActionCritic(nn.Module):
    """A critic whose ``net`` reads the views and the features joined with the one-hot actions:
    ``(*B, n, C, S, S)``, ``(*B, n, F)``, ``(*B, n, A)`` -> ``(*B, n, 1)``."""

    net: nn.Module
    n_actions: int

    def forward(
        self, observation: torch.Tensor, features: torch.Tensor, action: torch.Tensor
    ) -> torch.Tensor:
        check_actions(action, features, self.n_actions)
        return self.net(observation, torch.cat([features, action.to(features.dtype)], -1))


class CentralCritic(_ActionCritic):
    """Every agent's ``Q_i`` from the whole team's views, features and actions:
    ``(*B, n, C, S, S)``, ``(*B, n, F)``, one-hot ``(*B, n, A)`` -> ``(*B, n, 1)``.

    Args:
        n_agents: the team size the joint input is built for (exactly this many agents).
        in_channels, view_size, n_features, n_actions: one agent's view planes, view side,
            feature length and action count.
        trunk, hidden_sizes, channels: see :class:`~phalanx.modules.qnet.QNet` (``cnn``: 3x3
            convolutions over the ``n * C`` stacked planes).
        device: where the parameters live.

    Size: the first layer reads ``n * C`` planes (``cnn``: ``9 * n * C * channels[0]`` weights;
    ``mlp``: ``n * C * S * S * hidden_sizes[0]``), the first fully connected layer also
    ``n * (F + A)`` features, and the head writes ``n`` values: parameters grow linearly in
    ``n`` (see ``docs/baselines.md`` for measured sizes).
    """

    def __init__(
        self,
        *,
        n_agents: int,
        in_channels: int,
        view_size: int,
        n_features: int,
        n_actions: int,
        trunk: str = "cnn",
        hidden_sizes: Sequence[int] = (256, 256),
        channels: Sequence[int] = (32, 32),
        device: torch.device | str | None = None,
    ) -> None:
        super().__init__()
        self.n_agents, self.n_actions = n_agents, n_actions
        self.net = MultiAgentQNet(
            n_agents=n_agents,
            in_channels=in_channels,
            view_size=view_size,
            n_features=n_features + n_actions,
            n_actions=1,
            share_params=True,
            centralized=True,
            trunk=trunk,
            hidden_sizes=hidden_sizes,
            channels=channels,
            device=device,
        )


class PooledCritic(_ActionCritic):
    """Every agent's ``Q_i`` from its own view, features and action beside the team's mean:
    ``(*B, n, C, S, S)``, ``(*B, n, F)``, one-hot ``(*B, n, A)`` -> ``(*B, n, 1)``.

    A :class:`~phalanx.modules.PooledTeamQNet` over the features joined with the one-hot
    action: one encoder shared by the agents embeds each agent's own view (centred on it, so
    the input is spatially aligned), features and action, ``h_j``; the head reads
    ``(h_i, mean_j h_j)``. It is centralized (``Q_i`` depends on every agent's observation and
    action), its size does not grow with the team, and it serves any team size.

    Args:
        in_channels, view_size, n_features, n_actions: one agent's view planes, view side,
            feature length and action count.
        trunk, hidden_sizes, channels: the encoder's (see :class:`~phalanx.modules.qnet.QNet`).
        device: where the parameters live.
    """

    def __init__(
        self,
        *,
        in_channels: int,
        view_size: int,
        n_features: int,
        n_actions: int,
        trunk: str = "mlp",
        hidden_sizes: Sequence[int] = (256, 256),
        channels: Sequence[int] = (32, 32),
        device: torch.device | str | None = None,
    ) -> None:
        super().__init__()
        self.n_actions = n_actions
        self.net = PooledTeamQNet(
            in_channels=in_channels,
            view_size=view_size,
            n_features=n_features + n_actions,
            n_actions=1,
            trunk=trunk,
            hidden_sizes=hidden_sizes,
            channels=channels,
            device=device,
        )


class PooledHeadsCritic(nn.Module):
    """Every agent's ``Q_i`` with one output per own action: ``(*B, n, C, S, S)``,
    ``(*B, n, F)``, one-hot ``(*B, n, A)`` -> ``(*B, n, 1)``.

    An encoder reads agent ``i``'s own view and features (not its action), ``e_i``; a second
    encoder reads each agent's view, features and action, ``g_j``; a head over
    ``(e_i, mean_{j != i} g_j)`` writes ``A`` values, one per action of agent ``i``, and
    ``Q_i`` is the entry its one-hot action selects (COMA's critic layout, Foerster et al. 2018).
    The own action thus picks an output instead of being one input among ``C*S*S + F + A``, so
    the critic cannot rank actions by noise while it values the state well (with
    :class:`PooledCritic` on the sanity task, ``Q_i`` of an agent standing on a landmark
    spread by 0.5 over its five actions, although staying there earns +10 at once). Aligned
    views, any team size; on a team of one the teammates' mean is zero.

    Args:
        in_channels, view_size, n_features, n_actions: one agent's view planes, view side,
            feature length and action count.
        trunk, hidden_sizes, channels: the encoders' (see :class:`~phalanx.modules.qnet.QNet`).
        device: where the parameters live.
    """

    def __init__(
        self,
        *,
        in_channels: int,
        view_size: int,
        n_features: int,
        n_actions: int,
        trunk: str = "mlp",
        hidden_sizes: Sequence[int] = (256, 256),
        channels: Sequence[int] = (32, 32),
        device: torch.device | str | None = None,
    ) -> None:
        super().__init__()
        self.n_actions = n_actions
        self.view_shape = (in_channels, view_size, view_size)
        sizes = dict(in_channels=in_channels, view_size=view_size, n_actions=1, trunk=trunk)
        body = dict(hidden_sizes=hidden_sizes, channels=channels, device=device)
        self.own = QNet(**sizes, n_features=n_features, **body)
        self.mates = QNet(**sizes, n_features=n_features + n_actions, **body)
        width = hidden_sizes[-1]
        self.head = nn.Sequential(
            nn.Linear(2 * width, width, device=device),
            nn.ReLU(),
            nn.Linear(width, n_actions, device=device),
        )

    def action_values(
        self, observation: torch.Tensor, features: torch.Tensor, action: torch.Tensor
    ) -> torch.Tensor:
        """``(*B, n, A)``: agent ``i``'s value of each of its own actions, the teammates
        acting as ``action`` says (agent ``i``'s own entry of ``action`` is not read)."""
        check_actions(action, features, self.n_actions)
        view = as_planes(observation, features, self.view_shape).to(features.dtype)
        own = self.own.features_of(view, features)
        mates = self.mates.features_of(view, torch.cat([features, action.to(features.dtype)], -1))
        n_agents = mates.shape[-2]
        others = (mates.sum(-2, keepdim=True) - mates) / max(n_agents - 1, 1)
        return self.head(torch.cat([own, others], -1))

    def forward(
        self, observation: torch.Tensor, features: torch.Tensor, action: torch.Tensor
    ) -> torch.Tensor:
        values = self.action_values(observation, features, action)
        return (values * action.to(values.dtype)).sum(-1, keepdim=True)


class GumbelSample(TensorDictModuleBase):
    """Reads logits ``(group, "action_value")`` ``(*B, n, A)``, writes ``(group, "action")``:
    the argmax, or (``explore`` and torchrl's exploration type RANDOM, the collectors' default)
    a sample of ``softmax(logits)`` drawn as ``argmax(logits + Gumbel noise)`` from torch's
    global RNG."""

    def __init__(self, *, group: str, explore: bool) -> None:
        super().__init__()
        self.explore = explore
        self.in_keys = [(group, "action_value")]
        self.out_keys = [(group, "action")]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        logits = tensordict.get(self.in_keys[0])
        if self.explore and exploration_type() in (ExplorationType.RANDOM, None):
            uniform = torch.rand_like(logits).clamp_(torch.finfo(logits.dtype).tiny, 1.0)
            logits = logits - torch.log(-torch.log(uniform))
        tensordict.set(self.out_keys[0], logits.argmax(-1))
        return tensordict


def make_gumbel_policy(
    *,
    actor: GumbelSoftmaxActor,
    env: EnvBase,
    group: str,
    explore: bool,
    epsilon: float | None = None,
) -> TensorDictSequential:
    """The policy of one group: reads ``(group, "observation")`` and ``(group, "features")``,
    writes the actor's logits to ``(group, "action_value")`` ``(*B, n, A)`` (the key where the
    Q-learners put their action values: each agent's greedy action is its argmax) and
    ``(group, "action")`` ``(*B, n)``. ``explore``: Gumbel sampling; ``epsilon`` adds
    :class:`~torchrl.modules.EGreedyModule` (uniform random actions with that probability, its
    ``eps`` buffer set by the learner's schedule); without ``explore`` it is a fixed evaluation
    epsilon, which acts under every exploration type (``FixedEGreedyModule``). Stateful actors
    act through :class:`~phalanx.modules.StatefulQModule` (their GRU state carried from step
    to step)."""
    if actor.stateful:
        logits: TensorDictModuleBase = StatefulQModule(actor.net, group=group)
    else:
        logits = TensorDictModule(
            actor.net,
            in_keys=[(group, "observation"), (group, "features")],
            out_keys=[(group, "action_value")],
        )
    modules: list[TensorDictModuleBase] = [logits, GumbelSample(group=group, explore=explore)]
    if epsilon is not None:
        # without Gumbel sampling it is a fixed evaluation epsilon: it acts under every type
        device = next(actor.parameters()).device
        modules.append(
            epsilon_module(env, group, epsilon, device=device, always_explore=not explore)
        )
    return TensorDictSequential(*modules)
