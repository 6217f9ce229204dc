"""Plumbing shared by the Phalanx grid environments: group specs and seeding.

Both :class:`~phalanx.envs.FormationEnv` and :class:`~phalanx.envs.BattleEnv` follow torchrl's
multi-agent convention: ``env.group_map`` names the groups, each group's entries are nested
under the group name with batch ``[B, n]``, and the root ``done``/``terminated``/``truncated``
``[B, 1]`` end the episode (only the root ``_reset`` is honoured on partial resets).
"""

from __future__ import annotations

from collections.abc import Mapping

import torch
from torchrl.data import Binary, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase


def _done_entries(shape: tuple[int, ...], device: torch.device) -> dict[str, Categorical]:
    return {
        key: Categorical(2, shape=(*shape, 1), dtype=torch.bool, device=device)
        for key in ("done", "terminated", "truncated")
    }


class GridEnvBase(EnvBase):
    """Base class: builds the specs of ``groups`` and owns the seeded generator.

    Args:
        num_envs: number of batched sub-environments ``B``.
        groups: group name -> number of agents ``n`` in that group.
        n_channels: observation planes ``C``; views are ``[B, n, C, 2k+1, 2k+1]`` uint8.
        view_radius: ``k``.
        n_features: length ``F`` of the per-agent feature vector.
        n_actions: size of the discrete action space.
        flag_key: per-agent bool entry (``"alive"`` or ``"committed"``).
        root_metrics: root float entries written every step (``coverage``, ``n_alive_red``...),
            each of shape ``[B]``.
        device: torch device of every tensor.
        seed: seed of :attr:`generator` (spawns, contested cells, random shapes).
    """

    batch_locked = True

    def __init__(
        self,
        *,
        num_envs: int,
        groups: Mapping[str, int],
        n_channels: int,
        view_radius: int,
        n_features: int,
        n_actions: int,
        flag_key: str,
        root_metrics: tuple[str, ...],
        device: torch.device | str = "cpu",
        seed: int | None = None,
    ) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs}.")
        if view_radius < 0:
            raise ValueError(f"view_radius must be >= 0, got {view_radius}.")
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        self.num_envs = num_envs
        self.view_radius = view_radius
        self.n_actions = n_actions
        self.flag_key = flag_key
        self.root_metrics = tuple(root_metrics)
        self._group_sizes = dict(groups)
        self.group_map = {group: [f"{group}_{i}" for i in range(n)] for group, n in groups.items()}
        self.generator = torch.Generator(device=self.device)
        self.generator.manual_seed(0 if seed is None else int(seed))
        self._make_specs(n_channels, n_features)

    def _make_specs(self, n_channels: int, n_features: int) -> None:
        side = 2 * self.view_radius + 1
        batch = (self.num_envs,)
        device = self.device
        observation, action, reward, done = {}, {}, {}, _done_entries(batch, device)
        for group, n in self._group_sizes.items():
            shape = (*batch, n)
            observation[group] = Composite(
                observation=Binary(
                    shape=(*shape, n_channels, side, side), dtype=torch.uint8, device=device
                ),
                features=Unbounded(shape=(*shape, n_features), device=device),
                **{self.flag_key: Categorical(2, shape=shape, dtype=torch.bool, device=device)},
                shape=shape,
                device=device,
            )
            action[group] = Composite(
                action=Categorical(self.n_actions, shape=shape, dtype=torch.int64, device=device),
                shape=shape,
                device=device,
            )
            reward[group] = Composite(
                reward=Unbounded(shape=(*shape, 1), device=device), shape=shape, device=device
            )
            done[group] = Composite(_done_entries(shape, device), shape=shape, device=device)
        for name in self.root_metrics:
            observation[name] = Unbounded(shape=batch, device=device)
        self.observation_spec = Composite(observation, shape=batch, device=device)
        self.action_spec = Composite(action, shape=batch, device=device)
        self.reward_spec = Composite(reward, shape=batch, device=device)
        self.done_spec = Composite(done, shape=batch, device=device)

    def _set_seed(self, seed: int | None) -> None:
        self.generator.manual_seed(0 if seed is None else int(seed))

    def reset_mask(self, tensordict) -> torch.Tensor:
        """``[B]`` bool: sub-envs to reset (all when no root ``_reset`` is given)."""
        if tensordict is not None and "_reset" in tensordict:
            return tensordict.get("_reset").reshape(self.num_envs).clone()
        return torch.ones(self.num_envs, dtype=torch.bool, device=self.device)
