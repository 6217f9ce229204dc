"""The fixed yardsticks, ``algo`` entries that train nothing: ``random`` (uniform random
actions, the floor every learner is compared with), the formation bot ``greedy`` and the battle
bot ``scripted`` (hand-written rules; a learned policy is expected to beat them)."""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Any, ClassVar

import torch
from torchrl.data import Categorical
from torchrl.envs import EnvBase

from phalanx.algorithms.base import (
    AlgorithmConfig,
    FixedPolicyLearner,
    GroupLearner,
    group_dims,
    register,
    unwrapped,
)
from phalanx.modules.random_policy import RandomGroupPolicy


@register
@dataclass
class RandomConfig(AlgorithmConfig):
    """Uniform random actions (trains nothing)."""

    name: ClassVar[str] = "random"

    def supports_env(self, env: EnvBase) -> bool:
        return all(
            isinstance(env.full_action_spec.get((group, "action"), None), Categorical)
            for group in env.group_map
        )

    def build(
        self, *, env: EnvBase, group: str, device: torch.device | str = "cpu", seed: int = 0
    ) -> GroupLearner:
        return FixedPolicyLearner(group=group, module=RandomGroupPolicy(env=env, group=group))


def _bot(
    policy_class: type, env: EnvBase, group: str, seed: int, **options: Any
) -> FixedPolicyLearner:
    parameters = inspect.signature(policy_class).parameters
    kwargs = {"group": group, **options}
    if "view_radius" in parameters:
        kwargs["view_radius"] = group_dims(env, group)["view_size"] // 2
    if "seed" in parameters:
        kwargs["seed"] = seed
    return FixedPolicyLearner(group=group, module=policy_class(**kwargs))


@register
@dataclass
class GreedyConfig(AlgorithmConfig):
    """The formation bot :class:`phalanx.modules.greedy.GreedyFormationPolicy` (trains nothing);
    with ``assist=search`` (and ``reachable_only``) it is the bot with a memory of the episode."""

    name: ClassVar[str] = "greedy"
    reachable_only: bool = False
    """Walk only to the landmarks a path inside the view leads to (the others count as not
    seen); ``false`` is the plain bot, the yardstick."""

    def supports_env(self, env: EnvBase) -> bool:
        """FormationEnv (the bot reads its observation channels)."""
        from phalanx.envs.formation import FormationEnv

        return isinstance(unwrapped(env), FormationEnv)

    def build(
        self, *, env: EnvBase, group: str, device: torch.device | str = "cpu", seed: int = 0
    ) -> GroupLearner:
        from phalanx.modules.greedy import GreedyFormationPolicy

        return _bot(GreedyFormationPolicy, env, group, seed, reachable_only=self.reachable_only)


@register
@dataclass
class ScriptedConfig(AlgorithmConfig):
    """The battle bot :class:`phalanx.modules.scripted.ScriptedBattlePolicy` (trains nothing)."""

    name: ClassVar[str] = "scripted"

    def supports_env(self, env: EnvBase) -> bool:
        """BattleEnv (the bot reads its observation channels and features)."""
        from phalanx.envs.battle import BattleEnv

        return isinstance(unwrapped(env), BattleEnv)

    def build(
        self, *, env: EnvBase, group: str, device: torch.device | str = "cpu", seed: int = 0
    ) -> GroupLearner:
        view_size = group_dims(env, group)["view_size"]
        if view_size < 3:
            raise ValueError(
                f"the scripted bot (algo=scripted, or as an opponent) needs env.view_radius >= 1, "
                f"got {view_size // 2}."
            )
        from phalanx.modules.scripted import ScriptedBattlePolicy

        return _bot(ScriptedBattlePolicy, env, group, seed)
