"""torchrl's :class:`~torchrl.objectives.DDPGLoss` keyed for one team of discrete MADDPG:
actors writing one-hot actions, a centralized critic writing every agent's ``Q_i``, TD(0)."""

from __future__ import annotations

from tensordict.nn import TensorDictModule, TensorDictModuleBase
from torch import nn
from torchrl.objectives import DDPGLoss, ValueEstimators


def make_maddpg_loss(
    actor: nn.Module | TensorDictModuleBase, critic: nn.Module, *, group: str, gamma: float
) -> DDPGLoss:
    """MSE critic loss and ``-Q_i(o, mu(o))`` actor loss over ``group``'s nested keys, masked to
    the agents active at ``t`` (``(group, "mask")``), with target actors and critic. ``actor``:
    a module ``(observation, features) -> one-hot actions``, or a tensordict module writing
    ``(group, "action_onehot")`` itself (stateful actors on sequences). ``n``-step windows
    are read from ``(group, "steps_to_next_obs")`` where the memory stores them."""
    views = [(group, "observation"), (group, "features")]
    if not isinstance(actor, TensorDictModuleBase):
        actor = TensorDictModule(actor, in_keys=views, out_keys=[(group, "action_onehot")])
    loss = DDPGLoss(
        actor,
        TensorDictModule(
            critic,
            in_keys=[*views, (group, "action_onehot")],
            out_keys=[(group, "state_action_value")],
        ),
        loss_function="l2",
        delay_actor=True,
        delay_value=True,
    )
    loss.set_keys(
        state_action_value=(group, "state_action_value"),
        reward=(group, "reward"),
        done=(group, "done"),
        terminated=(group, "terminated"),
        priority=(group, "td_error"),
        priority_weight="group_priority_weight",
    )
    loss.loss_mask_key = (group, "mask")
    loss.make_value_estimator(ValueEstimators.TD0, gamma=gamma)
    loss.value_estimator.set_keys(steps_to_next_obs=(group, "steps_to_next_obs"))
    return loss
