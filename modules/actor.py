"""Wrap a team Q-network into a torchrl policy for one group of a multi-agent env."""

from __future__ import annotations

from tensordict.nn import TensorDictModule, TensorDictModuleBase, TensorDictSequential
from torch import nn
from torchrl.data import Categorical, Composite
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.modules import EGreedyModule, QValueModule


class FixedEGreedyModule(EGreedyModule):
    """:class:`~torchrl.modules.EGreedyModule` that acts under every exploration type.

    torchrl's module explores only under ``ExplorationType.RANDOM``; evaluations run under
    ``DETERMINISTIC``, where a fixed evaluation epsilon (``exploration.eval_epsilon``) must
    still act. Its draws come from torch's global RNG, which evaluations seed.
    """

    def forward(self, tensordict):
        with set_exploration_type(ExplorationType.RANDOM):
            return super().forward(tensordict)


def group_action_spec(env: EnvBase, group: str) -> Composite:
    """``Composite({group: ...})`` of the group's unbatched action spec (the torchrl 0.14 pitfall:
    a grouped ``QValueModule`` needs the spec nested under the group)."""
    if group not in env.full_action_spec_unbatched:
        raise ValueError(f"group {group!r} is not in the env's groups {list(env.group_map)}.")
    return Composite({group: env.full_action_spec_unbatched[group]})


def agent_action_spec(env: EnvBase, group: str) -> Composite:
    """``Composite({group: {"action": Categorical(n_actions)}})`` for ONE agent, so that random
    actions expand to any team size (evaluation with more agents than trained)."""
    action = group_action_spec(env, group)[group, "action"]
    if not isinstance(action, Categorical):
        raise ValueError(
            f"group {group!r} needs a discrete (Categorical) action spec, got "
            f"{type(action).__name__}."
        )
    single = Categorical(action.space.n, shape=(), dtype=action.dtype, device=action.device)
    return Composite({group: Composite(action=single)})


def epsilon_module(
    env: EnvBase, group: str, epsilon: float, *, device, always_explore: bool
) -> EGreedyModule:
    """Uniform random actions for each agent of ``group`` with probability ``epsilon``: the
    learner's exploration (its ``eps`` buffer set from the schedule; acts under the RANDOM
    exploration type only) or, ``always_explore=True``, a fixed evaluation epsilon that acts
    under every type (:class:`FixedEGreedyModule`)."""
    egreedy = FixedEGreedyModule if always_explore else EGreedyModule
    return egreedy(
        spec=agent_action_spec(env, group),
        eps_init=float(epsilon),
        eps_end=0.0,
        annealing_num_steps=1,
        action_key=(group, "action"),
        device=device,
    )


def make_q_actor(
    *,
    net: nn.Module,
    env: EnvBase,
    group: str,
    epsilon: float | None = None,
    in_keys: tuple[str, ...] = ("observation", "features"),
    always_explore: bool = False,
    value_module: TensorDictModuleBase | None = None,
) -> TensorDictSequential:
    """Greedy (``epsilon=None``) or epsilon-greedy policy of one group.

    Reads ``(group, key)`` for ``key in in_keys`` (``(*B, n, C, H, W)`` and ``(*B, n, F)``),
    writes ``(group, "action_value")`` ``(*B, n, n_actions)``, ``(group, "action")`` ``(*B, n)``
    and ``(group, "chosen_action_value")``. Exploration draws, for each agent independently, a
    uniform random action with probability ``epsilon`` (:class:`~torchrl.modules.EGreedyModule`,
    whose ``eps`` buffer the learner sets from its schedule; it acts only under the RANDOM
    exploration type, the collectors' default; ``always_explore=True``: under every type, for a
    fixed evaluation epsilon). ``value_module``: a tensordict module writing
    ``(group, "action_value")`` itself, used instead of ``net`` on ``in_keys`` (a stateful
    network, :class:`~phalanx.modules.StatefulQModule`).
    """
    spec = group_action_spec(env, group)
    if value_module is None:
        value_module = TensorDictModule(
            net, in_keys=[(group, key) for key in in_keys], out_keys=[(group, "action_value")]
        )
    modules: list[TensorDictModuleBase] = [
        value_module,
        QValueModule(
            action_value_key=(group, "action_value"),
            out_keys=[(group, "action"), (group, "action_value"), (group, "chosen_action_value")],
            spec=spec,
        ),
    ]
    if epsilon is not None:
        parameter = next(net.parameters(), None)
        device = env.device if parameter is None else parameter.device
        modules.append(
            epsilon_module(env, group, epsilon, device=device, always_explore=always_explore)
        )
    return TensorDictSequential(*modules)
