"""torchrl's :class:`~torchrl.objectives.DQNLoss` keyed for a group: one agent's transitions
(shared and per-agent nets) or a team's, with a per-agent mask (joint nets)."""

from __future__ import annotations

from tensordict.nn import TensorDictModule, TensorDictModuleBase, TensorDictSequential
from torch import nn
from torchrl.modules import QValueModule
from torchrl.objectives import DQNLoss


def agent_value_network(net: nn.Module) -> TensorDictSequential:
    """``net`` reading one agent's ``observation``/``features`` and writing its greedy action."""
    return TensorDictSequential(
        TensorDictModule(net, in_keys=["observation", "features"], out_keys=["action_value"]),
        QValueModule(action_value_key="action_value", action_space="categorical"),
    )


def make_dqn_loss(
    value_network: TensorDictModuleBase,
    *,
    double_dqn: bool,
    gamma: float,
    group: str | None = None,
    delay_value: bool = True,
) -> DQNLoss:
    """Huber-loss DQN on ``value_network``; with ``group``, the team layout's nested keys, the
    per-agent mask ``(group, "mask")`` and the importance weights expanded to the team under
    the root ``group_priority_weight`` (a ``[B]`` weight would not broadcast against ``[B, n]``);
    ``n``-step windows are read from ``steps_to_next_obs`` (``(group, "steps_to_next_obs")``
    in the team layout) where the memory stores them."""
    loss = DQNLoss(
        value_network,
        loss_function="smooth_l1",
        delay_value=delay_value,
        double_dqn=double_dqn,
        action_space="categorical",
    )
    if group is not None:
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
    loss.loss_mask_key = None if group is None else (group, "mask")
    loss.make_value_estimator(gamma=gamma)
    if group is not None:
        loss.value_estimator.set_keys(steps_to_next_obs=(group, "steps_to_next_obs"))
    return loss
