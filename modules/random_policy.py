"""Uniform random actions for one group: the floor every learner is compared with."""

from __future__ import annotations

from phalanx.modules.actor import agent_action_spec
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import EnvBase


class RandomGroupPolicy(TensorDictModuleBase):
    """Writes ``(group, "action")`` ``[*B, n]``, uniform over the group's action spec (torch's
    global RNG, so the loop's seed fixes it), for any team size (read from the observation)."""

    def __init__(self, *, env: EnvBase, group: str) -> None:
        super().__init__()
        self.group = group
        self.action_spec = agent_action_spec(env, group)[group, "action"]
        self.in_keys = [(group, "observation")]
        self.out_keys = [(group, "action")]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        batch = tensordict.batch_size
        n_agents = tensordict.get((self.group, "observation")).shape[len(batch)]
        action = self.action_spec.expand(*batch, n_agents).rand()
        tensordict.set((self.group, "action"), action.to(tensordict.device or action.device))
        return tensordict
