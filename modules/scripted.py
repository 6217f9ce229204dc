"""The ``scripted`` battle bot: a fixed yardstick that learns nothing.

Per agent, from its own view only (``(group, "observation")`` uint8 ``[*B, n, C, 2k+1, 2k+1]``
laid out as :class:`~phalanx.envs.battle.BattleEnv` does: channel 0 walls/outside,
1 teammates, 2 opponents) and its facing (``(group, "features")[..., :4]``, one-hot
0 up, 1 right, 2 down, 3 left):

1. an opponent in the cell ahead: shoot (6);
2. else, with an opponent in view, take the nearest one (Manhattan distance; ties go to the
   first in reading order) and its main direction (the axis with the longer way; the
   horizontal one on a tie): turn toward that direction when not facing it (4 left, 5 right),
   else step toward the opponent: along the main axis while it is more than one cell away,
   else along the other axis, which leaves the opponent straight ahead;
3. else explore toward the enemy side (``red`` east, ``blue`` west unless ``enemy_side`` says
   otherwise): turn to face it, then walk; when the way is blocked by a wall or a teammate,
   sidestep up or down (a seeded draw).

Writes ``(group, "action")`` int64 ``[*B, n]`` (0 up, 1 down, 2 left, 3 right, 4 turn left,
5 turn right, 6 shoot). Dead agents get actions too; the env ignores them.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import Tensor

UP, DOWN, LEFT, RIGHT, TURN_LEFT, TURN_RIGHT, SHOOT = range(7)
WALLS, TEAMMATES, OPPONENTS = 0, 1, 2
#: move action along each facing direction (0 up, 1 right, 2 down, 3 left).
_MOVE_OF_FACING = (UP, RIGHT, DOWN, LEFT)
#: (d_row, d_col) of each facing direction.
_FACING_STEP = ((-1, 0), (0, 1), (1, 0), (0, -1))
_SIDES = {"east": 1, "west": 3}
_DEFAULT_SIDE = {"red": "east", "blue": "west"}


class ScriptedBattlePolicy(TensorDictModuleBase):
    """Face the nearest visible opponent and shoot it, else close in, else advance.

    Args:
        group: the env group it drives (``"red"`` or ``"blue"`` in
            :class:`~phalanx.envs.battle.BattleEnv`).
        enemy_side: ``"east"`` or ``"west"``, where the opponents start; ``None`` derives it
            from the group name (red -> east, blue -> west).
        seed: seed of the policy's generator (sidesteps while exploring).
    """

    def __init__(self, *, group: str, enemy_side: str | None = None, seed: int | None = 0) -> None:
        super().__init__()
        if enemy_side is None:
            if group not in _DEFAULT_SIDE:
                raise ValueError(
                    f"enemy_side must be given for group {group!r} (only red and blue have a "
                    "default side)."
                )
            enemy_side = _DEFAULT_SIDE[group]
        if enemy_side not in _SIDES:
            raise ValueError(f"enemy_side must be 'east' or 'west', got {enemy_side!r}.")
        self.group = group
        self.enemy_side = enemy_side
        self.seed = 0 if seed is None else int(seed)
        self.in_keys = [(group, "observation"), (group, "features")]
        self.out_keys = [(group, "action")]
        self._generators: dict[torch.device, torch.Generator] = {}
        self.register_buffer("_move_of_facing", torch.tensor(_MOVE_OF_FACING), persistent=False)
        self.register_buffer("_facing_step", torch.tensor(_FACING_STEP), persistent=False)

    def _generator(self, device: torch.device) -> torch.Generator:
        if device not in self._generators:
            self._generators[device] = torch.Generator(device=device).manual_seed(self.seed)
        return self._generators[device]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        observation = tensordict.get((self.group, "observation"))
        features = tensordict.get((self.group, "features"))
        if observation.ndim < 4 or observation.shape[-1] != observation.shape[-2]:
            raise ValueError(
                "ScriptedBattlePolicy expects observations [*B, n, C, 2k+1, 2k+1], got shape "
                f"{tuple(observation.shape)}."
            )
        batch = observation.shape[:-3]
        action = self.act(
            observation.reshape(-1, *observation.shape[-3:]),
            features.reshape(-1, features.shape[-1]).argmax(-1),
        )
        tensordict.set((self.group, "action"), action.view(batch))
        return tensordict

    def act(self, observation: Tensor, facing: Tensor) -> Tensor:
        """Actions ``[M]`` from views ``[M, C, S, S]`` and facings ``[M]``."""
        agents, _, side, _ = observation.shape
        if side < 3:
            raise ValueError(
                "ScriptedBattlePolicy needs view_radius >= 1 (views of side >= 3), "
                f"got side {side}."
            )
        radius = side // 2
        device = observation.device
        span = torch.arange(side, device=device) - radius
        d_row = span.view(-1, 1).expand(side, side).reshape(-1)
        d_col = span.view(1, -1).expand(side, side).reshape(-1)
        opponents = observation[:, OPPONENTS].reshape(agents, -1).bool()
        blocked = (observation[:, WALLS] | observation[:, TEAMMATES]).reshape(agents, -1).bool()
        rows = torch.arange(agents, device=device)
        step = self._facing_step[facing]
        ahead = (step[:, 0] + radius) * side + step[:, 1] + radius
        opponent_ahead = opponents[rows, ahead]

        # Nearest visible opponent (reading order breaks ties: argmin returns the first).
        distance = (d_row.abs() + d_col.abs()).expand(agents, -1)
        nearest = torch.where(opponents, distance, side * side).argmin(-1)
        visible = opponents.any(-1)
        to_row, to_col = d_row[nearest], d_col[nearest]
        vertical = to_row.abs() > to_col.abs()
        main = torch.where(vertical, torch.where(to_row < 0, 0, 2), torch.where(to_col > 0, 1, 3))
        other = torch.where(vertical, torch.where(to_col > 0, 1, 3), torch.where(to_row < 0, 0, 2))
        main_far = torch.where(vertical, to_row.abs(), to_col.abs()) > 1
        approach = torch.where(main_far, self._move_of_facing[main], self._move_of_facing[other])
        chase = torch.where(facing == main, approach, self._turn_toward(facing, main))

        # Explore: face the enemy side, walk there, sidestep when blocked.
        enemy = torch.full_like(facing, _SIDES[self.enemy_side])
        enemy_step = self._facing_step[enemy]
        way = (enemy_step[:, 0] + radius) * side + enemy_step[:, 1] + radius
        way_blocked = blocked[rows, way]
        sidestep = torch.where(
            torch.rand(agents, generator=self._generator(device), device=device) < 0.5, UP, DOWN
        )
        walk = torch.where(way_blocked, sidestep, self._move_of_facing[enemy])
        explore = torch.where(facing == enemy, walk, self._turn_toward(facing, enemy))

        action = torch.where(visible, chase, explore)
        return torch.where(opponent_ahead, SHOOT, action)

    @staticmethod
    def _turn_toward(facing: Tensor, direction: Tensor) -> Tensor:
        """Turn action (4 left, 5 right) that brings ``facing`` closer to ``direction``."""
        clockwise = (direction - facing) % 4
        return torch.where(clockwise == 3, TURN_LEFT, TURN_RIGHT)
