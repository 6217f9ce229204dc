"""BattleEnv: two teams of grid agents shoot it out (thesis chapters 3 and 4).

=================  ==========================================================================
Agents             groups ``red`` (``red_0`` ...) and ``blue``; ``n_per_team`` each (a ``layout``
                   may give the teams different sizes); agent index = reading order of a layout
Observation        ``(group, "observation")`` uint8 0/1 ``[B, n, 8, 2k+1, 2k+1]`` centred on the
                   agent, not rotated: 0 walls/obstacles/outside, 1 teammates, 2 opponents,
                   3 wounded agents (hp below the maximum, either team), 4-7 agents facing up,
                   right, down, left (either team). ``(group, "features")`` float ``[B, n, 13]``:
                   own facing one-hot (4), own hp / max hp (1), last action one-hot (7, all zero
                   after a reset), agent id ``i / (n - 1)`` (1). ``(group, "alive")`` ``[B, n]``.
                   Dead agents see all zeros (observation and features).
Actions            ``(group, "action")`` int64 ``[B, n]`` in 0..6: 0 up, 1 down, 2 left, 3 right
                   (facing unchanged), 4 turn left, 5 turn right, 6 shoot the one cell ahead.
                   Facing: 0 up, 1 right, 2 down, 3 left (turn right = +1 mod 4); red starts
                   facing east, blue west.
Rewards            table 4.1 (:class:`BattleRewards`): -0.01 per step for each agent alive at the
                   start of the step; -0.01 for shooting an empty cell, a wall, the outside or
                   a teammate (no friendly fire); +1 to the shooter and -1 to the target per hit;
                   an agent whose hp reaches 0 dies: -5 to it and +5 to every shooter that hit
                   it in that step. Dead agents get 0 afterwards.
Episode end        terminated when a team has no living agent, truncated at ``max_steps``.
                   Root metrics ``[B]`` float: ``n_alive_red``, ``n_alive_blue``, ``winner``
                   (0 while the episode runs and for a draw, 1 red, 2 blue; set on the step that
                   ends the episode: the team with more living agents wins).
=================  ==========================================================================

Order within a step: shots resolve on the positions at the start of the step (two shooters
on one target both hit; mutual shots both land), then the dead are removed (they no longer
occupy cells), then the living move with :func:`~phalanx.envs.grid.resolve_moves` (a move into
a wall, the border or a cell occupied at the start of the step fails; one random winner per
contested free cell) and turn.

Per-group ``terminated`` is True for dead agents and for everyone once the episode
terminates; per-group ``truncated`` is True for the living at truncation. Only the root
``done`` ends (and resets) an episode, so torchrl's collectors keep stepping envs with dead
agents in them.

Speed: all ``2n`` agents of both teams are handled as one batch. The eight observation planes
of a cell are packed into the eight bits of one byte, so every agent's view is one
``index_select`` of its ``2k+1`` window rows (runs of ``2k+1`` bytes of the flat grid)
followed by one masked copy per channel that unpacks the bits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from torch import Tensor

from .base import GridEnvBase
from .grid import random_free_cells, resolve_moves

N_ACTIONS = 7
SHOOT = 6
N_CHANNELS = 8
N_FEATURES = 13
#: "no last action" code used after a reset (its one-hot is all zero).
NO_ACTION = N_ACTIONS
#: (d_row, d_col) of the four facings: up, right, down, left.
FACING_DELTA = torch.tensor([[-1, 0], [0, 1], [1, 0], [0, -1]], dtype=torch.int64)
#: (d_row, d_col) of each action (only 0..3 move).
ACTION_DELTA = torch.tensor(
    [[-1, 0], [1, 0], [0, -1], [0, 1], [0, 0], [0, 0], [0, 0]], dtype=torch.int64
)
#: facing change of each action (4 turn left, 5 turn right).
ACTION_TURN = torch.tensor([0, 0, 0, 0, 3, 1, 0], dtype=torch.int64)
FACING_EAST, FACING_WEST = 1, 3
LAYOUT_CHARS = "#.RB"


@dataclass(frozen=True)
class BattleRewards:
    """Reward table of the battle (defaults: thesis table 4.1).

    Attributes:
        step: every agent alive at the start of a step.
        attack_miss: shooting an empty cell, a wall, the outside or a teammate.
        attack_hit: the shooter, per hit on an opponent.
        attacked: the target, per hit it takes.
        death: an agent whose hp reaches 0.
        kill: every shooter that hit an agent in the step it died.
    """

    step: float = -0.01
    attack_miss: float = -0.01
    attack_hit: float = 1.0
    attacked: float = -1.0
    death: float = -5.0
    kill: float = 5.0


def parse_layout(layout: str) -> tuple[Tensor, Tensor, Tensor]:
    """ASCII map -> ``(walls [H, W] bool, red_pos [n_red, 2], blue_pos [n_blue, 2])``.

    ``#`` wall, ``.`` floor, ``R`` red agent, ``B`` blue agent; agents in reading order.
    """
    rows = [line.strip() for line in layout.strip().splitlines() if line.strip()]
    if not rows:
        raise ValueError("layout is empty.")
    width = len(rows[0])
    for row in rows:
        if len(row) != width:
            raise ValueError(f"layout rows must have equal length, got {len(row)} and {width}.")
        for char in row:
            if char not in LAYOUT_CHARS:
                raise ValueError(f"layout has unknown character {char!r} (allowed: # . R B).")
    walls = torch.tensor([[char == "#" for char in row] for row in rows], dtype=torch.bool)
    teams = {}
    for char in "RB":
        cells = [(r, c) for r, row in enumerate(rows) for c, ch in enumerate(row) if ch == char]
        if not cells:
            raise ValueError(f"layout needs at least one {char!r} agent.")
        teams[char] = torch.tensor(cells, dtype=torch.int64)
    return walls, teams["R"], teams["B"]


def spawn_side(height: int, width: int, n_per_team: int) -> int:
    """Side of each team's square spawn area: twice the cells the team needs, at least."""
    side = math.ceil(math.sqrt(2 * n_per_team))
    if side > height or 2 * side > width:
        raise ValueError(
            f"n_per_team={n_per_team} needs two {side}x{side} spawn squares side by side, "
            f"which do not fit a {height}x{width} grid."
        )
    return side


class BattleEnv(GridEnvBase):
    """Two-team battle on a grid; see the module docstring for the full rules.

    Args:
        num_envs: batched sub-environments ``B``.
        height, width: grid size (taken from ``layout`` when one is given).
        n_per_team: agents per team (taken from ``layout`` when one is given).
        view_radius: ``k``; views are ``(2k+1) x (2k+1)``.
        max_steps: truncation horizon.
        hp: hits an agent survives minus one (dies on the ``hp``-th hit).
        obstacle_density: share of the cells outside the spawn squares that become walls
            (redrawn at every reset; random maps only).
        layout: ASCII map (``#`` wall, ``.`` floor, ``R`` red facing east, ``B`` blue facing
            west) that fixes the grid and the teams; every reset restores it.
        rewards: the reward table.
        device: torch device.
        seed: seed of the env's generator (spawns, obstacles, contested cells).
    """

    def __init__(
        self,
        *,
        num_envs: int = 1,
        height: int | None = None,
        width: int | None = None,
        n_per_team: int | None = None,
        view_radius: int = 6,
        max_steps: int = 1000,
        hp: int = 3,
        obstacle_density: float = 0.0,
        layout: str | None = None,
        rewards: BattleRewards | None = None,
        device: torch.device | str = "cpu",
        seed: int | None = None,
    ) -> None:
        if max_steps < 1:
            raise ValueError(f"max_steps must be a positive integer, got {max_steps}.")
        if hp < 1:
            raise ValueError(f"hp must be a positive integer, got {hp}.")
        if not 0.0 <= obstacle_density < 1.0:
            raise ValueError(f"obstacle_density must be in [0, 1), got {obstacle_density}.")
        if layout is not None:
            if obstacle_density:
                raise ValueError(
                    f"obstacle_density={obstacle_density} cannot be combined with a layout "
                    "(draw walls in the layout)."
                )
            layout_walls, red_pos, blue_pos = parse_layout(layout)
            height, width = layout_walls.shape
            n_red, n_blue = len(red_pos), len(blue_pos)
        else:
            for name, value in (("height", height), ("width", width), ("n_per_team", n_per_team)):
                if value is None or value < 1:
                    raise ValueError(f"{name} must be a positive integer, got {value}.")
            n_red = n_blue = n_per_team
        super().__init__(
            num_envs=num_envs,
            groups={"red": n_red, "blue": n_blue},
            n_channels=N_CHANNELS,
            view_radius=view_radius,
            n_features=N_FEATURES,
            n_actions=N_ACTIONS,
            flag_key="alive",
            root_metrics=("n_alive_red", "n_alive_blue", "winner"),
            device=device,
            seed=seed,
        )
        self.height, self.width = height, width
        self.n_red, self.n_blue = n_red, n_blue
        self.n_agents = n_red + n_blue
        self.max_steps = max_steps
        self.max_hp = hp
        self.obstacle_density = obstacle_density
        self.rewards = BattleRewards() if rewards is None else rewards
        self.layout = layout
        if layout is None:
            side = spawn_side(height, width, n_per_team)
            self._spawn_areas = self._make_spawn_areas(side)
        else:
            self._layout_walls = layout_walls.to(self.device).view(1, -1)
            self._layout_pos = torch.cat([red_pos, blue_pos]).to(self.device)
        self._make_constants()
        self._allocate_state()

    # ------------------------------------------------------------------ set-up
    def _make_spawn_areas(self, side: int) -> Tensor:
        """``[2, H*W]`` bool: red's square in the west half, blue's mirrored in the east."""
        top = (self.height - side) // 2
        left = max(0, self.width // 4 - side // 2)
        areas = torch.zeros(2, self.height, self.width, dtype=torch.bool, device=self.device)
        areas[0, top : top + side, left : left + side] = True
        areas[1, top : top + side, self.width - left - side : self.width - left] = True
        return areas.view(2, -1)

    def _make_constants(self) -> None:
        device, radius = self.device, self.view_radius
        side = 2 * radius + 1
        self._padded_width = self.width + 2 * radius
        padded_height = self.height + 2 * radius
        # Each view order's grid has `side` extra zero rows at the bottom: dead agents read
        # their all-zero view there.
        self._order_cells = (padded_height + side) * self._padded_width
        self._zero_base = padded_height * self._padded_width
        span = torch.arange(side, device=device)
        self._row_offsets = span * self._padded_width
        self._is_blue = torch.arange(self.n_agents, device=device) >= self.n_red
        self._order_offset = self._is_blue.long() * self._order_cells
        # Bit c of a cell's byte is observation channel c.
        self._order_starts = torch.tensor([0, self._order_cells], device=device).view(1, 2, 1)
        team_bits = torch.tensor([[1 << 1, 1 << 2], [1 << 2, 1 << 1]], device=device)
        self._team_code = team_bits[:, self._is_blue.long()]  # [view order, N]
        self._facing_code = 1 << (4 + torch.arange(4, device=device))
        self._wounded_code = 1 << 3
        self._facing_delta = FACING_DELTA.to(device)
        self._action_delta = ACTION_DELTA.to(device)
        self._action_turn = ACTION_TURN.to(device)
        # Feature rows for every (facing, last action incl. "none", hp) triple, plus a zero
        # row for dead agents; the agent id column is filled per step.
        facing, last, hp = torch.meshgrid(
            torch.arange(4),
            torch.arange(N_ACTIONS + 1),
            torch.arange(self.max_hp + 1),
            indexing="ij",
        )
        table = torch.zeros(4 * (N_ACTIONS + 1) * (self.max_hp + 1) + 1, N_FEATURES)
        rows = torch.arange(facing.numel())
        table[rows, facing.reshape(-1)] = 1.0
        table[rows, 4] = hp.reshape(-1).float() / self.max_hp
        has_last = last.reshape(-1) < N_ACTIONS
        table[rows[has_last], 5 + last.reshape(-1)[has_last]] = 1.0
        self._feature_table = table.to(device)
        self._dead_feature_row = table.shape[0] - 1
        within = torch.cat([torch.arange(self.n_red), torch.arange(self.n_blue)]).float()
        sizes = torch.where(self._is_blue.cpu(), self.n_blue, self.n_red).float()
        self._agent_id = (within / (sizes - 1).clamp(min=1)).to(device)

    def _allocate_state(self) -> None:
        batch, n, device = self.num_envs, self.n_agents, self.device
        cells = self.height * self.width
        self._walls = torch.zeros(batch, cells, dtype=torch.bool, device=device)
        self._wall_bits = torch.zeros(
            batch, 2 * self._order_cells, dtype=torch.uint8, device=device
        )
        self._pos = torch.zeros(batch, n, 2, dtype=torch.int64, device=device)
        self._facing = torch.zeros(batch, n, dtype=torch.int64, device=device)
        self._hp = torch.zeros(batch, n, dtype=torch.int64, device=device)
        self._alive = torch.zeros(batch, n, dtype=torch.bool, device=device)
        self._last_action = torch.full((batch, n), NO_ACTION, dtype=torch.int64, device=device)
        self._steps = torch.zeros(batch, dtype=torch.int64, device=device)
        self._agent_range = torch.arange(n, device=device).expand(batch, n)
        self._owner = torch.empty(batch, cells + 2, dtype=torch.int64, device=device)
        self._hits_taken = torch.empty(batch, n + 1, dtype=torch.int64, device=device)
        side = 2 * self.view_radius + 1
        self._env_offset = (torch.arange(batch, device=device) * 2 * self._order_cells).view(-1, 1)
        self._row_buffer = torch.empty(batch, n, side, dtype=torch.int64, device=device)
        self._bits_buffer = torch.empty(batch * n * side, side, dtype=torch.uint8, device=device)

    # ------------------------------------------------------------------ reset
    def _draw_start(self) -> tuple[Tensor, Tensor]:
        """Walls ``[B, H*W]`` and positions ``[B, N, 2]`` of a fresh episode in every env."""
        batch, cells = self.num_envs, self.height * self.width
        if self.layout is not None:
            walls = self._layout_walls.expand(batch, cells)
            return walls, self._layout_pos.expand(batch, -1, -1)
        areas = self._spawn_areas
        walls = torch.zeros(batch, cells, dtype=torch.bool, device=self.device)
        if self.obstacle_density > 0:
            draws = torch.rand(batch, cells, generator=self.generator, device=self.device)
            walls = (draws < self.obstacle_density) & ~areas.any(0)
        free = areas.unsqueeze(0).expand(batch, 2, cells).reshape(batch * 2, cells)
        cell = random_free_cells(free, self.n_red, self.generator).view(batch, self.n_agents)
        pos = torch.stack([cell // self.width, cell % self.width], dim=-1)
        return walls, pos

    def _wall_bit_grid(self, walls: Tensor) -> Tensor:
        """``[B, 2 * order_cells]`` uint8: wall/outside bit of both view orders, padded."""
        batch, radius = walls.shape[0], self.view_radius
        side = 2 * radius + 1
        grid = walls.view(batch, 1, self.height, self.width).to(torch.uint8)
        grid = torch.nn.functional.pad(grid, (radius, radius, radius, radius), value=1)
        grid = torch.nn.functional.pad(grid, (0, 0, 0, side), value=0)
        return grid.view(batch, -1).repeat(1, 2)

    def _reset(self, tensordict: TensorDictBase | None, **kwargs) -> TensorDictBase:
        mask = self.reset_mask(tensordict)
        walls, pos = self._draw_start()
        facing = torch.where(self._is_blue, FACING_WEST, FACING_EAST).expand_as(self._facing)
        keep_env = ~mask.view(-1, 1)
        self._walls = torch.where(keep_env, self._walls, walls)
        self._wall_bits = torch.where(keep_env, self._wall_bits, self._wall_bit_grid(walls))
        self._pos = torch.where(keep_env.unsqueeze(-1), self._pos, pos)
        self._facing = torch.where(keep_env, self._facing, facing)
        self._hp = torch.where(keep_env, self._hp, self.max_hp)
        self._alive = self._alive | mask.view(-1, 1)
        self._last_action = torch.where(keep_env, self._last_action, NO_ACTION)
        self._steps = torch.where(mask, 0, self._steps)
        no_done = torch.zeros(self.num_envs, 1, dtype=torch.bool, device=self.device)
        return self._output(no_done, no_done, reward=None)

    # ------------------------------------------------------------------ step
    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = torch.cat([tensordict["red", "action"], tensordict["blue", "action"]], dim=1)
        alive_start = self._alive
        rewards = self.rewards
        reward = alive_start.float() * rewards.step
        hit, target, hits_taken = self._resolve_shots(action, alive_start)
        shot = alive_start & (action == SHOOT)
        hp = self._hp - hits_taken
        died = alive_start & (hp <= 0)
        killed = hit & died.gather(1, target.clamp(0, self.n_agents - 1))
        reward += (
            (shot & ~hit) * rewards.attack_miss
            + hit * rewards.attack_hit
            + hits_taken * rewards.attacked
            + died * rewards.death
            + killed * rewards.kill
        )
        alive = alive_start & ~died
        self._hp = hp.clamp_(min=0)
        self._alive = alive
        self._pos, _ = resolve_moves(
            self._pos,
            self._action_delta[action],
            alive & (action < 4),
            self._walls,
            alive,
            self.height,
            self.width,
            self.generator,
        )
        turn = torch.where(alive, self._action_turn[action], 0)
        self._facing = (self._facing + turn) % 4
        self._last_action = torch.where(alive_start, action, self._last_action)
        self._steps += 1
        n_red_alive = alive[:, : self.n_red].sum(1)
        n_blue_alive = alive[:, self.n_red :].sum(1)
        terminated = ((n_red_alive == 0) | (n_blue_alive == 0)).view(-1, 1)
        truncated = (self._steps >= self.max_steps).view(-1, 1) & ~terminated
        return self._output(terminated, truncated, reward)

    def _resolve_shots(self, action: Tensor, alive: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """Hits of this step on the start-of-step positions.

        Returns ``hit [B, N]`` (the agent shot an opponent), ``target [B, N]`` (index of the
        agent in the cell ahead, -1 if none) and ``hits_taken [B, N]`` int64.
        """
        cells = self.height * self.width
        ahead = self._pos + self._facing_delta[self._facing]
        inside = (
            (ahead[..., 0] >= 0)
            & (ahead[..., 0] < self.height)
            & (ahead[..., 1] >= 0)
            & (ahead[..., 1] < self.width)
        )
        # owner: agent index per cell, -1 if empty; cell `cells` collects the dead, cell
        # `cells + 1` stays -1 and stands for the outside.
        cell = self._pos[..., 0] * self.width + self._pos[..., 1]
        owner = self._owner.fill_(-1)
        owner.scatter_(1, torch.where(alive, cell, cells), self._agent_range)
        ahead_cell = torch.where(inside, ahead[..., 0] * self.width + ahead[..., 1], cells + 1)
        target = owner.gather(1, ahead_cell)
        shoots = alive & (action == SHOOT)
        hit = shoots & (target >= 0) & ((target >= self.n_red) != self._is_blue)
        hits_taken = self._hits_taken.zero_()
        hits_taken.scatter_add_(1, torch.where(hit, target, self.n_agents), hit.long())
        return hit, target, hits_taken[:, : self.n_agents].clone()

    # ------------------------------------------------------------------ outputs
    def _views(self) -> Tensor:
        """``[B, N, 8, S, S]`` uint8 views of every agent (zeros for the dead)."""
        batch, n = self.num_envs, self.n_agents
        radius, padded_width = self.view_radius, self._padded_width
        rows, cols = self._pos[..., 0], self._pos[..., 1]
        code = self._team_code + self._facing_code[self._facing].unsqueeze(1)
        code = code + (self._hp < self.max_hp).unsqueeze(1) * self._wounded_code
        code = (code * self._alive.unsqueeze(1)).to(torch.uint8)
        padded_cell = (rows + radius) * padded_width + cols + radius
        order_cell = padded_cell.unsqueeze(1) + self._order_starts
        cells = self._wall_bits.scatter_add(1, order_cell.view(batch, 2 * n), code.view(batch, -1))
        corner = torch.where(self._alive, rows * padded_width + cols, self._zero_base)
        corner = corner + self._order_offset + self._env_offset
        # Every window row is a run of S bytes: read them as rows of an overlapping strided
        # view of the flat grid (one index per window row, not per cell).
        side = 2 * radius + 1
        flat = cells.view(-1)
        runs = flat.as_strided((flat.numel() - side + 1, side), (1, 1))
        row_start = torch.add(corner.unsqueeze(-1), self._row_offsets, out=self._row_buffer)
        bits = torch.index_select(runs, 0, row_start.view(-1), out=self._bits_buffer)
        bits = bits.view(batch, n, -1)
        # One masked copy per channel into the output, then 2^c -> 1: faster than a broadcast
        # shift over all channels at once.
        views = torch.empty(
            batch, n, N_CHANNELS, side * side, dtype=torch.uint8, device=self.device
        )
        for channel in range(N_CHANNELS):
            torch.bitwise_and(bits, 1 << channel, out=views[:, :, channel])
        return views.clamp_(max=1).view(batch, n, N_CHANNELS, side, side)

    def _features(self) -> Tensor:
        """``[B, N, 13]`` float features (zeros for the dead)."""
        row = (self._facing * (N_ACTIONS + 1) + self._last_action) * (self.max_hp + 1) + self._hp
        row = torch.where(self._alive, row, self._dead_feature_row)
        features = self._feature_table[row]
        features[..., -1] = self._agent_id * self._alive
        return features

    def _output(self, terminated: Tensor, truncated: Tensor, reward: Tensor | None) -> TensorDict:
        alive = self._alive
        done = terminated | truncated
        views, features = self._views(), self._features()
        agent_terminated = (~alive | terminated).unsqueeze(-1)
        agent_truncated = (alive & truncated).unsqueeze(-1)
        agent_done = agent_terminated | agent_truncated
        n_red_alive = alive[:, : self.n_red].sum(1).float()
        n_blue_alive = alive[:, self.n_red :].sum(1).float()
        winner = (n_red_alive > n_blue_alive).float() + 2 * (n_blue_alive > n_red_alive).float()
        out = {
            "done": done,
            "terminated": terminated,
            "truncated": truncated,
            "n_alive_red": n_red_alive,
            "n_alive_blue": n_blue_alive,
            "winner": winner * done.view(-1),
        }
        if reward is not None:
            reward = reward.unsqueeze(-1)
        for group, part in (("red", slice(0, self.n_red)), ("blue", slice(self.n_red, None))):
            entries = {
                "observation": views[:, part],
                "features": features[:, part],
                "alive": alive[:, part],
                "done": agent_done[:, part],
                "terminated": agent_terminated[:, part],
                "truncated": agent_truncated[:, part],
            }
            if reward is not None:
                entries["reward"] = reward[:, part]
            out[group] = TensorDict(entries, batch_size=alive[:, part].shape)
        return TensorDict(out, batch_size=self.batch_size, device=self.device)

    # ------------------------------------------------------------------ misc
    def render(self, env_index: int = 0, cell: int | None = None):
        """RGB frame ``[H*cell, W*cell, 3]`` uint8 of sub-env ``env_index`` (see render.py)."""
        from .render import draw_grid

        if not 0 <= env_index < self.num_envs:
            raise ValueError(f"env_index must be in [0, {self.num_envs}), got {env_index}.")
        return draw_grid(
            walls=self._walls[env_index].view(self.height, self.width).cpu().numpy(),
            landmarks=[],
            positions=self._pos[env_index].cpu().numpy(),
            teams=self._is_blue.long().cpu().numpy(),
            committed=None,
            alive=self._alive[env_index].cpu().numpy(),
            facing=self._facing[env_index].cpu().numpy(),
            hp=(self._hp[env_index].float() / self.max_hp).cpu().numpy(),
            cell=cell,
        )

    def snapshot(self) -> dict[str, Tensor]:
        """Copies of the internal state (positions, facing, hp, alive, walls), for tests."""
        return {
            "pos": self._pos.clone(),
            "facing": self._facing.clone(),
            "hp": self._hp.clone(),
            "alive": self._alive.clone(),
            "walls": self._walls.view(-1, self.height, self.width).clone(),
        }
