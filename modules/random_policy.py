"""Uniform random actions for one group: the floor every learner is compared with."""

from __future__ import annotations

from phalanx.modules.actor import group_action_spec
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import EnvBase


class RandomGroupPolicy(TensorDictModuleBase):
    """Writes ``(group, "action")`` ``[*B, n]``, uniform over the group's action spec (torch's
    global RNG, so the loop's seed fixes it). Reads nothing but the group's batch shape."""

    def __init__(self, *, env: EnvBase, group: str) -> None:
        super().__init__()
        self.group = group
        self.action_spec = group_action_spec(env, group)[group, "action"]
        self.in_keys = []
        self.out_keys = [(group, "action")]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        batch = tensordict.batch_size
        action = self.action_spec.expand(*batch, *self.action_spec.shape).rand()
        tensordict.set((self.group, "action"), action.to(tensordict.device or action.device))
        return tensordict
