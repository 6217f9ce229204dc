"""Q-networks over local views: one agent's net, the dueling head, the multi-agent wrapper.

Every network here reads the observation planes as ``(*B, n_agents, C, H, W)`` uint8 (cast to
float inside) and the feature vector as ``(*B, n_agents, F)``, and writes the Q-values
``(*B, n_agents, n_actions)``. :class:`MultiAgentQNet` follows torchrl's
:class:`~torchrl.modules.MultiAgentMLP`/:class:`~torchrl.modules.MultiAgentConvNet`:

- ``share_params=True, centralized=False``: ``shared`` mode, one net applied to each agent's own
  view (parameter sharing); any number of agents.
- ``share_params=False, centralized=False``: per-agent nets (MAPF-DQN), parameters stacked with
  ``TensorDict.from_modules`` and vmapped over the agent dim. With more agents than trained,
  agent ``i`` uses network ``i mod n_agents`` (or the agents' mean: ``extra_agents="mean"``);
  :class:`AgentMeanNet` runs every agent on the agents' mean network.
- ``recurrent=True`` (shared or per-agent): a GRU unrolls over the ``frames`` stacked in the view
  (the env's history, newest first), DRQN-style from a zero state at every call.
- ``share_params=True, centralized=True``: ``joint`` mode (thesis ch. 3 "tensorized" input): the
  ``n`` views stacked as channels, one net outputs every agent's Q-values; exactly ``n_agents``
  agents. (torchrl's centralized nets give every agent the same output; ours give each agent
  its own Q-values.)
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from phalanx.modules.linear import Linear
from tensordict import TensorDictBase
from torch import nn
from torchrl.modules.models.multiagent import MultiAgentNetBase

TRUNKS = ("mlp", "cnn")
#: how per-agent nets serve agents beyond the trained ones: network ``i mod n`` or their mean.
EXTRA_AGENTS = ("modulo", "mean")


class DuelingHead(nn.Module):
    """Dueling head (thesis eq. 2.14): ``Q = V + A - mean_a A``, per agent slot.

    Args:
        in_features: size of the body's output.
        n_actions: actions per agent ``|A|``.
        n_slots: number of agents whose Q-values the head writes (``n`` in joint mode, else 1).

    Input ``(*, in_features)``, output ``(*, n_slots * n_actions)``.
    """

    def __init__(self, *, in_features: int, n_actions: int, n_slots: int = 1) -> None:
        super().__init__()
        self.n_actions = n_actions
        self.n_slots = n_slots
        self.value = Linear(in_features, n_slots)
        self.advantage = Linear(in_features, n_slots * n_actions)

    def forward(self, hidden: torch.Tensor) -> torch.Tensor:
        value = self.value(hidden).unsqueeze(-1)
        advantage = self.advantage(hidden).unflatten(-1, (self.n_slots, self.n_actions))
        q_values = value + advantage - advantage.mean(-1, keepdim=True)
        return q_values.flatten(-2)


class GRUCell(nn.Module):
    """A GRU cell written with two linear layers, so that ``torch.vmap`` batches it over
    per-agent parameters (no fused RNN kernel). ``(*, in_features)``, ``(*, hidden)`` ->
    ``(*, hidden)``; the gates of :class:`torch.nn.GRUCell`."""

    def __init__(self, in_features: int, hidden: int) -> None:
        super().__init__()
        self.hidden = hidden
        self.input_gates = Linear(in_features, 3 * hidden)
        self.hidden_gates = Linear(hidden, 3 * hidden)

    def forward(self, inputs: torch.Tensor, state: torch.Tensor) -> torch.Tensor:
        return self.step(self.input_gates(inputs), state)

    def step(self, input_gates: torch.Tensor, state: torch.Tensor) -> torch.Tensor:
        """:meth:`forward` from the inputs' gate pre-activations ``input_gates(inputs)``
        (computed for a whole sequence at once)."""
        reset_in, update_in, new_in = input_gates.chunk(3, -1)
        reset_h, update_h, new_h = self.hidden_gates(state).chunk(3, -1)
        reset = torch.sigmoid(reset_in + reset_h)
        update = torch.sigmoid(update_in + update_h)
        new = torch.tanh(new_in + reset * new_h)
        return (1 - update) * new + update * state


def make_head(*, in_features: int, n_actions: int, n_slots: int = 1, dueling: bool) -> nn.Module:
    """The last layer: a linear layer or a :class:`DuelingHead`, ``n_slots * n_actions`` outputs."""
    if dueling:
        return DuelingHead(in_features=in_features, n_actions=n_actions, n_slots=n_slots)
    return Linear(in_features, n_slots * n_actions)


def make_trunk(
    trunk: str, *, in_channels: int, view_size: int, channels: Sequence[int]
) -> tuple[nn.Module, int]:
    """The trunk over ``(*, C, S, S)`` views and its output width: ``"mlp"`` flattens the
    view, ``"cnn"`` runs 3x3 convolutions (stride 1, padding 1) of ``channels`` first. A 1x1
    view (a vector observation) gets the ``"mlp"`` trunk either way (see :class:`QNet`)."""
    if trunk not in TRUNKS:
        raise ValueError(f"trunk must be one of {TRUNKS}, got {trunk!r}.")
    if trunk == "mlp" or view_size == 1:
        return nn.Flatten(-3), in_channels * view_size * view_size
    layers, last = [], in_channels
    for width in channels:
        layers += [nn.Conv2d(last, width, 3, stride=1, padding=1), nn.ReLU()]
        last = width
    return nn.Sequential(*layers, nn.Flatten(-3)), last * view_size * view_size


def make_body(in_features: int, widths: Sequence[int]) -> tuple[nn.Sequential, int]:
    """Linear + ReLU layers of ``widths`` after ``in_features`` inputs, and their output width
    (``in_features`` when ``widths`` is empty)."""
    layers, last = [], in_features
    for width in widths:
        layers += [Linear(last, width), nn.ReLU()]
        last = width
    return nn.Sequential(*layers), last


class QNet(nn.Module):
    """One network: a trunk over the view planes, the features joined, an MLP body, a head.

    Args:
        in_channels: planes ``C`` of the view.
        view_size: side ``S = 2k+1`` of the square view.
        n_features: length ``F`` of the feature vector.
        n_actions: actions per slot.
        n_slots: Q-value groups the head writes (agents, in joint mode).
        trunk: ``"mlp"`` (flattened view, thesis ch. 5) or ``"cnn"`` (3x3 convolutions, stride 1,
            padding 1, so views as small as 3x3 keep their size). A 1x1 view (a vector
            observation: VMAS, PettingZoo) has no neighbourhood to convolve, so ``"cnn"`` builds
            the ``"mlp"`` trunk there (two 3x3 convolutions over a 1x1 input are two narrow
            linear layers that read a ninth of their initial weights; on VMAS navigation they
            kept the centralized baseline below random).
        hidden_sizes: widths of the fully connected layers after the trunk.
        channels: output channels of each convolution (``cnn`` only).
        dueling: dueling head (eq. 2.14) instead of a linear one.
        frames: frames stacked along ``C`` (the env's view history, newest first).
        recurrent: encode each frame with the trunk and unroll a GRU of ``hidden_sizes[0]``
            units over them, oldest first, from a zero state; the features join its last state
            before the other ``hidden_sizes`` layers. Without it the frames are one flat input.

    Input ``(*, C, S, S)`` float and ``(*, F)``, output ``(*, n_slots * n_actions)``.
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
        frames: int = 1,
        recurrent: bool = False,
        device: torch.device | str | None = None,
    ) -> None:
        super().__init__()
        if not hidden_sizes:
            raise ValueError("hidden_sizes must name at least one layer, got an empty list.")
        if frames < 1 or in_channels % frames:
            raise ValueError(
                f"frames must be a positive divisor of in_channels={in_channels}, got {frames}."
            )
        self.view_shape = (in_channels, view_size, view_size)
        self.frames = frames
        frame_channels = in_channels // frames if recurrent else in_channels
        self.trunk, trunk_out = make_trunk(
            trunk, in_channels=frame_channels, view_size=view_size, channels=channels
        )
        self.recurrent = GRUCell(trunk_out, hidden_sizes[0]) if recurrent else None
        if recurrent:
            trunk_out, hidden_sizes = hidden_sizes[0], hidden_sizes[1:]
        self.body, last = make_body(trunk_out + n_features, hidden_sizes)
        self.head = make_head(
            in_features=last, n_actions=n_actions, n_slots=n_slots, dueling=dueling
        )
        if device is not None:
            self.to(device)

    def features_of(self, view: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        """Everything but the head: ``(*, C, S, S)``, ``(*, F)`` -> ``(*, hidden_sizes[-1])``."""
        batch = view.shape[:-3]
        if self.recurrent is not None:
            view = view.unflatten(-3, (self.frames, -1))
        flat_view = view.reshape(-1, *view.shape[-3:])
        encoded = self.trunk(flat_view).reshape(*view.shape[:-3], -1)
        if self.recurrent is not None:
            state = encoded.new_zeros(*batch, self.recurrent.hidden)
            for frame in reversed(range(self.frames)):
                state = self.recurrent(encoded[..., frame, :], state)
            encoded = state
        return self.body(torch.cat([encoded, features], -1))

    def forward(self, view: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        return self.head(self.features_of(view, features))


def as_planes(observation: torch.Tensor, features: torch.Tensor, view_shape: tuple) -> torch.Tensor:
    """The observation as ``(*B, n_agents, C, H, W)``; raises a ValueError for other shapes.

    A vector observation ``(*B, n_agents, D)`` (VMAS, PettingZoo wrappers) is read as ``D``
    planes of size 1x1 when the net was built with ``view_size=1`` and ``in_channels=D``.
    """
    if (
        tuple(view_shape[1:]) == (1, 1)
        and observation.shape[:-1] == features.shape[:-1]
        and observation.shape[-1] == view_shape[0]
    ):
        observation = observation[..., None, None]
    if (
        observation.ndim < 4
        or tuple(observation.shape[-3:]) != tuple(view_shape)
        or features.shape[:-1] != observation.shape[:-3]
    ):
        raise ValueError(
            "expected observation (*B, n_agents, C, H, W) with (C, H, W) = "
            f"{tuple(view_shape)} and features (*B, n_agents, F), got observation "
            f"{tuple(observation.shape)} and features {tuple(features.shape)}."
        )
    return observation


class MultiAgentQNet(MultiAgentNetBase):
    """Q-values of a team: ``(*B, n_agents, C, H, W)`` uint8 + ``(*B, n_agents, F)`` ->
    ``(*B, n_agents, n_actions)``.

    Args:
        n_agents: agents the parameters are built for (per-agent nets, joint input size).
        in_channels, view_size, n_features, n_actions: one agent's view planes, view side,
            feature length and action count.
        share_params: one network for all agents (``True``) or one per agent (``False``).
        centralized: joint input (the agents' views stacked as channels, every agent's Q-values
            out); requires ``share_params=True`` and exactly ``n_agents`` agents.
        trunk, hidden_sizes, channels, dueling, frames, recurrent: see :class:`QNet`
            (``recurrent`` needs ``centralized=False``).
        identical_init: per-agent nets all start from agent 0's initial weights (MAPF-DQN: the
            mean of independently initialised nets is no useful network, hidden units being
            unaligned; from a common start the agents' nets stay close enough to average).
        extra_agents: per-agent nets with more agents than ``n_agents``: agent ``i`` uses
            network ``i mod n_agents`` (``"modulo"``) or, beyond the first ``n_agents``, the
            mean of all agents' networks (``"mean"``, MAPF-DQN's target network theta^-).
        device: where the parameters live.

    A vector observation ``(*B, n_agents, D)`` is accepted with ``in_channels=D, view_size=1``.
    With ``share_params=False`` and more agents than ``n_agents`` (evaluation on a larger team),
    extra agents get networks as ``extra_agents`` says; with fewer, the first networks are used.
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
        centralized: bool,
        trunk: str = "mlp",
        hidden_sizes: Sequence[int] = (256, 256),
        channels: Sequence[int] = (32, 32),
        dueling: bool = False,
        frames: int = 1,
        recurrent: bool = False,
        identical_init: bool = False,
        extra_agents: str = "modulo",
        device: torch.device | str | None = None,
    ) -> None:
        if n_agents < 1:
            raise ValueError(f"n_agents must be a positive integer, got {n_agents}.")
        if extra_agents not in EXTRA_AGENTS:
            raise ValueError(f"extra_agents must be one of {EXTRA_AGENTS}, got {extra_agents!r}.")
        self.extra_agents = extra_agents
        if centralized and not share_params:
            raise ValueError(
                "centralized=True needs share_params=True (one joint network per team), got "
                "share_params=False."
            )
        if centralized and recurrent:
            raise ValueError(
                "recurrent=True unrolls one agent's frames; it needs centralized=False, got a "
                "joint network."
            )
        self.view_shape = (in_channels, view_size, view_size)
        self.n_actions = n_actions
        slots = n_agents if centralized else 1
        super().__init__(
            n_agents=n_agents,
            centralized=centralized,
            share_params=share_params,
            agent_dim=-2,
            device=device,
            in_channels=in_channels * slots,
            view_size=view_size,
            n_features=n_features * slots,
            n_actions=n_actions,
            n_slots=slots,
            trunk=trunk,
            hidden_sizes=tuple(hidden_sizes),
            channels=tuple(channels),
            dueling=dueling,
            frames=frames,
            recurrent=recurrent,
        )
        if identical_init and not share_params:
            for value in self.params.values(True, True):
                value.data.copy_(value.data[:1].expand_as(value))

    def _build_single_net(self, *, device, **kwargs) -> QNet:
        return QNet(device=device, **kwargs)

    def _pre_forward_check(self, inputs):
        return inputs

    def forward(self, observation: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        view = as_planes(observation, features, self.view_shape).to(features.dtype)
        n_agents = view.shape[-4]
        if self.centralized:
            return self._forward_joint(view, features)
        if self.share_params:
            with self.params.to_module(self._empty_net, preserve_module_state=False):
                return self._empty_net(view, features)
        agent_dim = view.ndim - 4
        if n_agents <= self.n_agents:
            return self._per_agent(self._params_for(n_agents), view, features, agent_dim)
        if self.extra_agents == "modulo":
            return self._modulo(view, features, agent_dim)
        first = self._per_agent(
            self.params,
            view.narrow(agent_dim, 0, self.n_agents),
            features.narrow(agent_dim, 0, self.n_agents),
            agent_dim,
        )
        rest = self._on_mean(
            view.narrow(agent_dim, self.n_agents, n_agents - self.n_agents),
            features.narrow(agent_dim, self.n_agents, n_agents - self.n_agents),
        )
        return torch.cat([first, rest], agent_dim)

    def forward_mean(self, observation: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        """Every agent, however many, on the mean of the per-agent networks' weights (eq. 5.1's
        theta^-, from the current weights)."""
        if self.share_params or self.centralized:
            raise ValueError("the agents' mean network needs per-agent nets (share_params=False).")
        view = as_planes(observation, features, self.view_shape).to(features.dtype)
        return self._on_mean(view, features)

    def _on_mean(self, view: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        mean = self.params.apply(lambda p: p.mean(0), batch_size=[])
        with mean.to_module(self._empty_net, preserve_module_state=False):
            return self._empty_net(view, features)

    def _per_agent(
        self, params: TensorDictBase, view: torch.Tensor, features: torch.Tensor, agent_dim: int
    ) -> torch.Tensor:
        """Network ``i`` of ``params`` on the agents at index ``i`` of dim ``agent_dim``."""
        return self.vmap_func_module(
            self._empty_net,
            in_dims=(0, agent_dim, agent_dim),
            out_dims=(agent_dim,),
            randomness=self.vmap_randomness,
        )(params, view, features)

    def _modulo(self, view: torch.Tensor, features: torch.Tensor, agent_dim: int) -> torch.Tensor:
        """More agents ``N`` than networks ``n``, agent ``i`` on network ``i mod n``: the team,
        wrapped round to a multiple of ``n``, cut into chunks of ``n`` agents, each network
        runs on its agent of every chunk at once (no per-agent copy of the parameters)."""
        n_agents, n = view.shape[agent_dim], self.n_agents
        chunks = -(-n_agents // n)
        index = torch.arange(chunks * n, device=view.device) % n_agents
        view = view.index_select(agent_dim, index).unflatten(agent_dim, (chunks, n))
        features = features.index_select(agent_dim, index).unflatten(agent_dim, (chunks, n))
        q_values = self._per_agent(self.params, view, features, agent_dim + 1)
        return q_values.flatten(agent_dim, agent_dim + 1).narrow(agent_dim, 0, n_agents)

    def _params_for(self, n_agents: int) -> TensorDictBase:
        """Per-agent parameters ``[n_agents, ...]`` for a team of any size (see class doc)."""
        if n_agents == self.n_agents:
            return self.params
        index = torch.arange(n_agents, device=self.params.device) % self.n_agents
        params = self.params[index]
        if self.extra_agents == "mean" and n_agents > self.n_agents:
            mean = self.params.apply(lambda p: p.mean(0, keepdim=True), batch_size=[1])
            extra = mean.expand(n_agents - self.n_agents)
            params = torch.cat([params[: self.n_agents], extra.to_tensordict()], 0)
        return params

    def _forward_joint(self, view: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        n_agents = view.shape[-4]
        if n_agents != self.n_agents:
            raise ValueError(
                f"a centralized (joint) network is built for exactly n_agents={self.n_agents}, got "
                f"observation (*B, n_agents, C, H, W) = {tuple(view.shape)}; use decentralize() "
                "for other team sizes."
            )
        joint_view = view.flatten(-4, -3)
        joint_features = features.flatten(-2)
        with self.params.to_module(self._empty_net, preserve_module_state=False):
            q_values = self._empty_net(joint_view, joint_features)
        return q_values.unflatten(-1, (n_agents, self.n_actions))


class AgentMeanNet(nn.Module):
    """A per-agent :class:`MultiAgentQNet` seen as one network: every agent acts with the mean
    of the agents' current weights (MAPF-DQN's averaged network, eq. 5.1), each on its own
    view; the per-agent parameters stay the ones that train."""

    def __init__(self, net: MultiAgentQNet) -> None:
        super().__init__()
        self.net = net

    def forward(self, observation: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        return self.net.forward_mean(observation, features)
