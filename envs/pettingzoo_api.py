"""Phalanx grid envs as PettingZoo parallel envs, for frameworks outside TorchRL.

=============  ===============================================================================
Agents         ``env.group_map``'s names, group after group: ``team0_0, team0_1, ...`` for
               FormationEnv, ``red_0, ..., blue_0, ...`` for BattleEnv.
Observation    per agent ``Dict(observation=Box(0, 1, (C, S, S), uint8),
               features=Box(-inf, inf, (F,), float32))``, ``S = 2 * view_radius + 1``.
Actions        per agent ``Discrete(env.n_actions)`` (5 formation, 7 battle).
Rewards        the torch env's ``(group, "reward")`` of that agent.
Episode end    an agent terminates when its ``(group, "terminated")`` is set (committed in
               the formation, dead in the battle) and truncates at ``max_steps``; it then
               leaves ``agents``. After the episode ends ``agents`` is empty until ``reset``.
Render         ``render_mode="rgb_array"``: ``render()`` returns ``env.render(0)``
               (``[H*cell, W*cell, 3]`` uint8).
=============  ===============================================================================

The adapter wraps any env that follows the :class:`~phalanx.envs.base.GridEnvBase` contract
with ``num_envs=1``; actions of agents that already left are sent as 0.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium
import numpy as np
import torch
from pettingzoo import ParallelEnv
from tensordict import TensorDictBase
from torchrl.envs import EnvBase
from torchrl.envs.utils import step_mdp

RENDER_MODES = ("rgb_array",)


class GridParallelEnv(ParallelEnv):
    """PettingZoo parallel view of one Phalanx grid env (``num_envs=1``).

    Args:
        env: a :class:`~phalanx.envs.base.GridEnvBase` env with batch size ``[1]``.
        render_mode: ``None`` or ``"rgb_array"``.
    """

    metadata = {"render_modes": list(RENDER_MODES), "name": "phalanx_grid"}

    def __init__(self, env: EnvBase, *, render_mode: str | None = None) -> None:
        if tuple(env.batch_size) != (1,):
            raise ValueError(
                "a PettingZoo env wraps one grid (num_envs=1), got batch size "
                f"{tuple(env.batch_size)}."
            )
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}.")
        self.env = env
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "name": f"phalanx_{type(env).__name__}"}
        self._slots = {
            agent: (group, index)
            for group, agents in env.group_map.items()
            for index, agent in enumerate(agents)
        }
        self.possible_agents = list(self._slots)
        self._observation_spaces, self._action_spaces = {}, {}
        for agent, (group, _) in self._slots.items():
            observation, action = self._make_spaces(group)
            self._observation_spaces[agent] = observation
            self._action_spaces[agent] = action
        self.agents: list[str] = []
        self._state: TensorDictBase | None = None

    def _make_spaces(self, group: str) -> tuple[gymnasium.spaces.Dict, gymnasium.spaces.Discrete]:
        spec = self.env.observation_spec[group]
        view_shape = tuple(spec["observation"].shape[2:])
        n_features = spec["features"].shape[-1]
        observation = gymnasium.spaces.Dict(
            {
                "observation": gymnasium.spaces.Box(0, 1, view_shape, dtype=np.uint8),
                "features": gymnasium.spaces.Box(-np.inf, np.inf, (n_features,), dtype=np.float32),
            }
        )
        action = gymnasium.spaces.Discrete(int(self.env.action_spec[group, "action"].space.n))
        return observation, action

    def observation_space(self, agent: str) -> gymnasium.spaces.Dict:
        """The agent's space (the same object on every call, as PettingZoo requires)."""
        self._slot(agent)
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Discrete:
        """The agent's space (the same object on every call, as PettingZoo requires)."""
        self._slot(agent)
        return self._action_spaces[agent]

    def _slot(self, agent: str) -> tuple[str, int]:
        if agent not in self._slots:
            raise ValueError(f"unknown agent {agent!r}; agents are {self.possible_agents[:4]}...")
        return self._slots[agent]

    def reset(
        self, seed: int | None = None, options: dict | None = None
    ) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, dict]]:
        if seed is not None:
            self.env.set_seed(seed)
        self._state = self.env.reset()
        self.agents = list(self.possible_agents)
        observations = self._observations(self._state, self.agents)
        return observations, {agent: {} for agent in self.agents}

    def step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        if self._state is None:
            raise ValueError("call reset() before step().")
        if not self.agents:
            raise ValueError("the episode is over (no agents left); call reset().")
        for agent, value in actions.items():
            if not self.action_space(agent).contains(value):
                raise ValueError(
                    f"action {value!r} of {agent!r} is not in {self.action_space(agent)}."
                )
        state = self._state
        for group, agents in self.env.group_map.items():
            chosen = [int(actions.get(agent, 0)) for agent in agents]
            action = torch.tensor([chosen], dtype=torch.int64, device=self.env.device)
            state.set((group, "action"), action)
        state = self.env.step(state)
        result = state.get("next")
        acting = self.agents
        observations = self._observations(result, acting)
        rewards, terminations, truncations = self._outcomes(result, acting)
        self.agents = [a for a in acting if not (terminations[a] or truncations[a])]
        self._state = step_mdp(state)
        return observations, rewards, terminations, truncations, {a: {} for a in acting}

    def _observations(
        self, tensordict: TensorDictBase, agents: list[str]
    ) -> dict[str, dict[str, np.ndarray]]:
        arrays = {
            group: (
                tensordict.get((group, "observation"))[0].to(torch.uint8).cpu().numpy(),
                tensordict.get((group, "features"))[0].to(torch.float32).cpu().numpy(),
            )
            for group in self.env.group_map
        }
        observations = {}
        for agent in agents:
            group, index = self._slots[agent]
            views, features = arrays[group]
            observations[agent] = {"observation": views[index], "features": features[index]}
        return observations

    def _outcomes(
        self, tensordict: TensorDictBase, agents: list[str]
    ) -> tuple[dict[str, float], dict[str, bool], dict[str, bool]]:
        root_terminated = bool(tensordict.get("terminated").any())
        root_truncated = bool(tensordict.get("truncated").any()) and not root_terminated
        per_group = {
            group: (
                tensordict.get((group, "reward"))[0, :, 0].tolist(),
                tensordict.get((group, "terminated"))[0, :, 0].tolist(),
                tensordict.get((group, "truncated"))[0, :, 0].tolist(),
            )
            for group in self.env.group_map
        }
        rewards, terminations, truncations = {}, {}, {}
        for agent in agents:
            group, index = self._slots[agent]
            reward, terminated, truncated = (values[index] for values in per_group[group])
            rewards[agent] = float(reward)
            terminations[agent] = bool(terminated) or root_terminated
            truncations[agent] = (bool(truncated) or root_truncated) and not terminations[agent]
        return rewards, terminations, truncations

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gymnasium.logger.warn("render() needs render_mode='rgb_array' at construction.")
            return None
        return self.env.render(0)

    def close(self) -> None:
        self.env.close(raise_if_closed=False)


def to_parallel_env(
    env: EnvBase | Callable[[], EnvBase], *, render_mode: str | None = None
) -> GridParallelEnv:
    """Wrap a grid env with ``num_envs=1`` (or a callable that builds one) as a ParallelEnv."""
    if not isinstance(env, EnvBase):
        if not callable(env):
            raise ValueError(f"to_parallel_env needs an env or an env factory, got {env!r}.")
        env = env()
    return GridParallelEnv(env, render_mode=render_mode)


def _single_env_kwargs(name: str, kwargs: dict[str, Any]) -> dict[str, Any]:
    num_envs = kwargs.pop("num_envs", 1)
    if num_envs != 1:
        raise ValueError(f"{name} builds one grid (num_envs=1), got num_envs={num_envs!r}.")
    return {**kwargs, "num_envs": 1}


def formation_parallel_env(*, render_mode: str | None = None, **kwargs) -> GridParallelEnv:
    """:class:`~phalanx.envs.formation.FormationEnv` (``kwargs``: its arguments) for PettingZoo."""
    from .formation import FormationEnv

    env = FormationEnv(**_single_env_kwargs("formation_parallel_env", kwargs))
    return GridParallelEnv(env, render_mode=render_mode)


def battle_parallel_env(
    *,
    render_mode: str | None = None,
    height: int = 12,
    width: int = 12,
    n_per_team: int = 4,
    view_radius: int = 3,
    max_steps: int = 100,
    **kwargs,
) -> GridParallelEnv:
    """:class:`~phalanx.envs.battle.BattleEnv` (``kwargs``: its other arguments) for PettingZoo;
    by default a small 12x12 battle of 4 against 4 (``env=pettingzoo``'s default env)."""
    from .battle import BattleEnv

    sizes = {"height": height, "width": width, "n_per_team": n_per_team}
    sizes.update(view_radius=view_radius, max_steps=max_steps)
    env = BattleEnv(**_single_env_kwargs("battle_parallel_env", {**sizes, **kwargs}))
    return GridParallelEnv(env, render_mode=render_mode)
