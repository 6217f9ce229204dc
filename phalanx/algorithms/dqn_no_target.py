"""``dqn_no_target``: DQN bootstrapping from the online network itself, without a target
network (the DQN of Mnih et al. 2013, before the 2015 paper added one): the worked example of
``docs/adding-an-algorithm.md``. Everything else is ``dqn``'s (modes, trunks, double target,
dueling head, memory, exploration); ``target_update_interval`` is unused."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from phalanx.algorithms.base import register
from phalanx.algorithms.dqn import DQNConfig, QLearner


class NoTargetQLearner(QLearner):
    """:class:`QLearner` whose loss bootstraps from the online network (``delay_value=False``)."""

    delay_value: ClassVar[bool] = False


@register
@dataclass
class NoTargetDQNConfig(DQNConfig):
    """DQN without a target network (module docstring)."""

    name: ClassVar[str] = "dqn_no_target"
    learner_class: ClassVar[type[QLearner]] = NoTargetQLearner
