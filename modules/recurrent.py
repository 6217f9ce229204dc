"""A Q-network whose GRU state lasts the whole episode (DRQN with stored state, sequence replay).

:class:`StatefulQNet` is one agent's network: the view through the trunk, joined with the
features, into a GRU cell whose state carries over from step to step; the GRU's output through
the body to the head. :class:`StatefulMultiAgentQNet` holds a team's networks as
:class:`~phalanx.modules.qnet.MultiAgentQNet` does (one shared, or one per agent, vmapped), and
:class:`StatefulQModule` is the tensordict module around it:

- acting (a collector step, ``[*B, n]`` agents): reads ``(group, "observation")``,
  ``(group, "features")``, the state ``(group, "rnn_state")`` ``[*B, n, H]`` and the root
  ``is_init`` (an episode starts: the state restarts from zeros), writes
  ``(group, "action_value")`` and ``("next", group, "rnn_state")``, which the env step carries
  to the next step. :meth:`StatefulQModule.make_tensordict_primer` declares the state, so a
  torchrl collector adds the :class:`~torchrl.envs.TensorDictPrimer` and
  :class:`~torchrl.envs.InitTracker` to the env itself; without them (an evaluation loop of
  ``env.step`` and ``step_mdp`` from a reset) a missing state counts as zeros.
- training (a replayed sequence ``[*B, L]`` of one agent's steps, see
  :func:`phalanx.collectors.agent_sequences`): reads the steps' ``observation``,
  ``features`` and ``is_init`` and the state stored at the sequence's start,
  ``rnn_state`` (``[*B, L, H]``, its first step read), and unrolls the GRU over the ``L``
  steps; the first ``burn_in`` steps only warm the state (no gradient). For the bootstrap
  target it is called on the ``next`` entries, which :func:`with_context` gives the sequence
  itself as context: the state after step ``t`` then takes one more GRU step on step ``t``'s
  next observation, so every step's target, the last one's and a truncated episode's
  included, reads its true next observation.

So torchrl's :class:`~torchrl.objectives.DQNLoss` (double target, Huber loss, prioritized
weights, per-step mask) trains it unchanged, and MAPF-DQN's averaged target
(:class:`~phalanx.losses.AgentMeanHardUpdate`) averages its GRU like any other layer.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from phalanx.modules.qnet import (
    GRUCell,
    MultiAgentQNet,
    as_planes,
    make_body,
    make_head,
    make_trunk,
)
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import nn
from torchrl.data import Composite, Unbounded
from torchrl.envs import TensorDictPrimer

#: the GRU state's key in a group (acting) or at a replayed sequence's root (training).
STATE_KEY = "rnn_state"
#: the replayed sequence's own entries, given to its ``next`` entries for the target.
CONTEXT_KEYS = ("observation", "features", "is_init", STATE_KEY)


def context_key(key: str) -> str:
    """Where :func:`with_context` puts a sequence's ``key`` inside its ``next`` entries."""
    return f"context_{key}"


def with_context(sequence: TensorDictBase) -> TensorDictBase:
    """``sequence`` (``[*B, L]`` steps, ``rnn_state`` ``[*B, H]``) with its own observation,
    features, ``is_init`` and start state copied (by reference) into ``next`` as
    ``context_<key>``, so that a call on the ``next`` entries alone can rebuild the state."""
    following = sequence.get("next")
    for key in CONTEXT_KEYS:
        following.set(context_key(key), sequence.get(key))
    if "steps_to_next_obs" in sequence:
        following.set(context_key("steps_to_next_obs"), sequence.get("steps_to_next_obs"))
    return sequence


class StatefulQNet(nn.Module):
    """One agent's network: trunk over the view, GRU cell over ``[trunk(view), features]`` whose
    state lasts the episode, then the body (``hidden_sizes[1:]``) and the head.

    Args:
        in_channels, view_size, n_features, n_actions, trunk, channels, dueling: as
            :class:`~phalanx.modules.qnet.QNet` (every frame of a stacked history is one input).
        hidden_sizes: the GRU's width, then the widths of the layers after it.
        n_slots: must be 1 (one agent's Q-values).

    :meth:`unroll`: ``view (*, T, C, S, S)``, ``features (*, T, F)``, ``state (*, H)``,
    ``is_init (*, T)`` -> Q-values ``(*, T, A)`` and the state after every step ``(*, T, H)``.
    """

    def __init__(
        self,
        *,
        in_channels: int,
        view_size: int,
        n_features: int,
        n_actions: int,
        n_slots: int = 1,
        trunk: str = "mlp",
        hidden_sizes: Sequence[int] = (256, 256),
        channels: Sequence[int] = (32, 32),
        dueling: bool = False,
        device: torch.device | str | None = None,
    ) -> None:
        super().__init__()
        if not hidden_sizes:
            raise ValueError("hidden_sizes must name at least the GRU's width, got none.")
        if n_slots != 1:
            raise ValueError(f"a stateful network writes one agent's Q-values, got {n_slots}.")
        self.trunk, trunk_out = make_trunk(
            trunk, in_channels=in_channels, view_size=view_size, channels=channels
        )
        self.hidden = int(hidden_sizes[0])
        self.gru = GRUCell(trunk_out + n_features, self.hidden)
        self.body, last = make_body(self.hidden, hidden_sizes[1:])
        self.head = make_head(in_features=last, n_actions=n_actions, dueling=dueling)
        if device is not None:
            self.to(device)

    def unroll(
        self,
        view: torch.Tensor,
        features: torch.Tensor,
        state: torch.Tensor,
        is_init: torch.Tensor,
        burn_in: int = 0,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Q-values and states of ``T`` steps from ``state`` (zeros where ``is_init``); the
        first ``burn_in`` steps run without gradient."""
        steps = view.shape[-4]
        flat = view.reshape(-1, *view.shape[-3:])
        encoded = self.trunk(flat).reshape(*view.shape[:-3], -1)
        gates = self.gru.input_gates(torch.cat([encoded, features], -1))
        keep = (~is_init.bool()).unsqueeze(-1).to(gates.dtype)
        states = []
        for step in range(steps):
            with torch.set_grad_enabled(torch.is_grad_enabled() and step >= burn_in):
                state = self.gru.step(gates[..., step, :], state * keep[..., step, :])
            if step + 1 == burn_in:
                state = state.detach()
            states.append(state)
        states = torch.stack(states, -2)
        return self.head(self.body(states)), states

    def forward(self, view, features, state, is_init):
        return self.unroll(view, features, state, is_init)


class StatefulMultiAgentQNet(MultiAgentQNet):
    """A team's :class:`StatefulQNet` (shared, or one per agent vmapped over the agent dim).

    Takes :class:`~phalanx.modules.qnet.MultiAgentQNet`'s arguments except ``centralized``
    (always ``False``), ``frames`` and ``recurrent``.

    :meth:`unroll`: ``view (*B, T, C, S, S)`` uint8 or float, ``features (*B, T, F)``,
    ``state (*B, H)``, ``is_init (*B, T)`` -> ``(*B, T, A)`` and ``(*B, T, H)``; per-agent
    nets give the agent at index ``i`` of dim ``agent_dim`` of ``*B`` network ``i``
    (``extra_agents`` for larger teams).
    """

    def __init__(self, **kwargs) -> None:
        fixed = {"centralized", "frames", "recurrent"} & set(kwargs)
        if fixed:
            raise ValueError(f"StatefulMultiAgentQNet fixes {sorted(fixed)}; do not pass them.")
        super().__init__(centralized=False, **kwargs)
        self.hidden = int(kwargs.get("hidden_sizes", (256,))[0])

    def _build_single_net(self, *, device, frames=1, recurrent=False, **kwargs) -> StatefulQNet:
        return StatefulQNet(device=device, **kwargs)

    def unroll(self, view, features, state, is_init, burn_in: int = 0, agent_dim: int = 0):
        """See the class docstring; ``agent_dim``: where ``n`` is in every input (per-agent
        nets)."""
        view = view.to(features.dtype)

        def run(params, *args):
            with params.to_module(self._empty_net, preserve_module_state=False):
                return self._empty_net.unroll(*args, burn_in=burn_in)

        if self.share_params:
            return run(self.params, view, features, state, is_init)
        params = self._params_for(state.shape[agent_dim])
        return torch.vmap(
            run,
            in_dims=(0, agent_dim, agent_dim, agent_dim, agent_dim),
            out_dims=(agent_dim, agent_dim),
            randomness="same",
        )(params, view, features, state, is_init)

    def step(
        self,
        observation: torch.Tensor,
        features: torch.Tensor,
        state: torch.Tensor,
        is_init: torch.Tensor | None = None,
        agent_dim: int | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """One step: ``observation (*B, C, S, S)`` (uint8 or float planes), ``features (*B,
        F)``, ``state (*B, H)`` and ``is_init (*B)`` (the state restarts from zeros there;
        ``None``: nowhere) -> Q-values ``(*B, A)`` and the state after the step ``(*B, H)``;
        ``agent_dim``: where ``n`` is in ``*B`` (default: the last of ``*B``)."""
        view = as_planes(observation, features, self.view_shape)
        if is_init is None:
            is_init = torch.zeros(features.shape[:-1], dtype=torch.bool, device=features.device)
        q_values, states = self.unroll(
            view.unsqueeze(-4),
            features.unsqueeze(-2),
            state,
            is_init.unsqueeze(-1),
            agent_dim=features.ndim - 2 if agent_dim is None else agent_dim,
        )
        return q_values.squeeze(-2), states.squeeze(-2)

    def forward(self, *args, **kwargs):
        return self.unroll(*args, **kwargs)


class StatefulQModule(TensorDictModuleBase):
    """The tensordict module of a :class:`StatefulMultiAgentQNet` (module docstring).

    Args:
        net: the team's networks.
        group: the group acted for.
        burn_in: steps of a replayed sequence that only warm the state.
    """

    def __init__(self, net: StatefulMultiAgentQNet, *, group: str, burn_in: int = 0) -> None:
        super().__init__()
        self.net, self.group, self.burn_in = net, group, int(burn_in)
        self.in_keys = [
            (group, "observation"),
            (group, "features"),
            (group, STATE_KEY),
            "is_init",
            "observation",
            "features",
            STATE_KEY,
        ]
        self.out_keys = [(group, "action_value"), ("next", group, STATE_KEY), "action_value"]

    def make_tensordict_primer(self) -> TensorDictPrimer:
        """The :class:`~torchrl.envs.TensorDictPrimer` declaring the state (zeros at reset)."""
        n_agents = self.net.n_agents
        state = Unbounded(shape=(n_agents, self.net.hidden))
        spec = Composite({self.group: Composite({STATE_KEY: state}, shape=(n_agents,))})
        return TensorDictPrimer(spec, default_value=0, expand_specs=True, reset_key="_reset")

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        if self.group in tensordict:
            return self._act(tensordict)
        if context_key("observation") in tensordict:
            return self._bootstrap(tensordict)
        return self._replay(tensordict)

    def _act(self, tensordict: TensorDictBase) -> TensorDictBase:
        """One env step of the team ``[*B, n]``."""
        group = tensordict.get(self.group)
        features = group.get("features")
        state = group.get(STATE_KEY, None)
        if state is None:
            state = features.new_zeros(*features.shape[:-1], self.net.hidden)
        is_init = tensordict.get("is_init", None)
        if is_init is not None:
            is_init = is_init.reshape(*tensordict.batch_size, 1).expand(features.shape[:-1])
        q_values, state = self.net.step(group.get("observation"), features, state, is_init)
        tensordict.set((self.group, "action_value"), q_values)
        tensordict.set(("next", self.group, STATE_KEY), state)
        return tensordict

    def _sequence_inputs(self, tensordict: TensorDictBase, prefix: str = ""):
        """A replayed sequence's view ``(*B, n, T, C, S, S)``, features, start state and
        ``is_init``; shared nets see one sequence per row (``n = 1``)."""
        features = tensordict.get(prefix + "features")
        view = as_planes(tensordict.get(prefix + "observation"), features, self.net.view_shape)
        state = tensordict.get(prefix + STATE_KEY)[..., 0, :]
        is_init = tensordict.get(prefix + "is_init").reshape(features.shape[:-1])
        return view, features, state, is_init

    @staticmethod
    def _agents(tensordict: TensorDictBase) -> int:
        """The agent dim of a replayed sample: ``[batch, n, L]`` (per-agent nets) -> 1."""
        return max(tensordict.ndim - 2, 0)

    def _replay(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Q-values ``[*B, L, A]`` of a replayed sequence ``[*B, L]``."""
        q_values, _ = self.net(
            *self._sequence_inputs(tensordict),
            burn_in=self.burn_in,
            agent_dim=self._agents(tensordict),
        )
        tensordict.set("action_value", q_values)
        return tensordict

    def _bootstrap(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Q-values of the next observation of each step of a sequence, from the state after
        the step (the ``next`` entries with :func:`with_context`)."""
        view, features, state, is_init = self._sequence_inputs(tensordict, "context_")
        agent_dim = self._agents(tensordict)
        _, states = self.net(
            view, features, state, is_init, burn_in=self.burn_in, agent_dim=agent_dim
        )
        steps = tensordict.get(context_key("steps_to_next_obs"), None)
        if steps is not None:
            # n-step windows: step t bootstraps from the next view of step t + K - 1
            time = torch.arange(steps.shape[-2], device=steps.device).view(-1, 1)
            last = (time + steps.long() - 1).expand(*steps.shape[:-1], states.shape[-1])
            states = states.gather(-2, last)
        q_values, _ = self.net.step(
            tensordict.get("observation"), tensordict.get("features"), states, agent_dim=agent_dim
        )
        tensordict.set("action_value", q_values)
        return tensordict
