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
occupy cells), then the living move by the rules of :func:`~phalanx.envs.grid.resolve_moves`
(a move into a wall, the border or a cell occupied at the start of the step fails; one winner,
drawn with the env's seeded generator, per contested free cell) and turn. The moves are
re-implemented here on flat cell indices for speed; the tests check them against
``resolve_moves``.

Per-group ``terminated`` is True for dead agents and for everyone once the episode
terminates; per-group ``truncated`` is True for the living at truncation. Only the root
``done`` ends (and resets) an episode, so torchrl's collectors keep stepping envs with dead
agents in them.

Speed: all ``2n`` agents of both teams are handled as one batch, on a flat grid padded with
wall, so moves and shots are single gathers/scatters with no bounds checks and no
``.item()`` syncs. The eight observation planes
of a cell are packed into the eight bits of one byte, so every agent's view is one
``index_select`` of its ``2k+1`` window rows (runs of ``2k+1`` bytes of the flat grid)
followed by one broadcast ``bitwise_and`` that unpacks the bits into the output.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from torch import Tensor

from .base import GridEnvBase
from .grid import random_free_cells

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
        hp: hit points; an agent dies on its ``hp``-th hit.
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
        """Index arithmetic of the padded grid, bit codes and lookup tables."""
        device, radius = self.device, self.view_radius
        side = 2 * radius + 1
        # Agents live on a flat grid padded by `pad` >= 1 cells of wall on every side, so
        # moves and shots need no bounds checks and views need no clipping.
        self._pad = pad = max(radius, 1)
        self._padded_width = width = self.width + 2 * pad
        self._padded_cells = (self.height + 2 * pad) * width
        # The view grid: two copies (one per view order: red sees red as teammates, blue
        # sees blue), each with `side` extra zero rows at the bottom where the dead read
        # their all-zero view.
        self._order_cells = self._padded_cells + side * width
        self._zero_corner = self._padded_cells
        self._row_offsets = torch.arange(side, device=device) * width
        self._corner_shift = -radius * width - radius
        self._is_blue = torch.arange(self.n_agents, device=device) >= self.n_red
        self._order_offset = self._is_blue.long() * self._order_cells
        self._order_starts = torch.tensor([0, self._order_cells], device=device)
        self._agent_index = torch.arange(self.n_agents, device=device)
        self._channel_masks = (1 << torch.arange(N_CHANNELS, device=device)).to(torch.uint8)
        self._channel_masks = self._channel_masks.view(1, 1, -1, 1)
        # Bit c of a cell's byte is observation channel c. code[state, agent, order] is the
        # byte agent i writes into view order `order`, state = facing * 2 + wounded (and
        # state 8 for the dead, who write nothing).
        team_bits = torch.tensor([[1 << 1, 1 << 2], [1 << 2, 1 << 1]])  # [agent team, order]
        facing = torch.arange(4).repeat_interleave(2)
        wounded = torch.arange(2).repeat(4)
        state_bits = torch.cat([(1 << (4 + facing)) + (wounded << 3), torch.zeros(1).long()])
        code = team_bits[self._is_blue.long().cpu()].unsqueeze(0) + state_bits.view(-1, 1, 1)
        code[-1] = 0
        self._code = code.to(torch.uint8).to(device)
        self._facing_step = (FACING_DELTA[:, 0] * width + FACING_DELTA[:, 1]).to(device)
        self._action_step = (ACTION_DELTA[:, 0] * width + ACTION_DELTA[:, 1]).to(device)
        self._action_turn = ACTION_TURN.to(device)
        # An opponent of agent i has an index in [first, last).
        self._opponent_first = torch.where(self._is_blue, 0, self.n_red)
        self._opponent_last = torch.where(self._is_blue, self.n_red, self.n_agents)
        self._team_onehot = torch.stack([~self._is_blue, self._is_blue], 1).float()
        self._make_feature_table()

    def _make_feature_table(self) -> None:
        """Feature rows for every (facing, last action incl. "none", hp), plus a zero row for
        the dead; the agent id column is filled per step."""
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
        self._feature_table = table.to(self.device)
        self._dead_feature_row = table.shape[0] - 1
        within = torch.cat([torch.arange(self.n_red), torch.arange(self.n_blue)]).float()
        sizes = torch.where(self._is_blue.cpu(), self.n_blue, self.n_red).float()
        self._agent_id = (within / (sizes - 1).clamp(min=1)).to(self.device)

    def _allocate_state(self) -> None:
        batch, n, device = self.num_envs, self.n_agents, self.device
        side = 2 * self.view_radius + 1
        int64 = {"dtype": torch.int64, "device": device}
        # Per env: owner template (-2 wall or outside, -1 floor) and the view grid's wall bits.
        self._owner_template = torch.full((batch, self._padded_cells + 1), -2, **int64)
        self._wall_bits = torch.zeros(
            batch, 2 * self._order_cells, dtype=torch.uint8, device=device
        )
        self._cell = torch.zeros(batch, n, **int64)
        self._facing = torch.zeros(batch, n, **int64)
        self._hp = torch.zeros(batch, n, **int64)
        self._alive = torch.zeros(batch, n, dtype=torch.bool, device=device)
        self._last_action = torch.full((batch, n), NO_ACTION, **int64)
        self._steps = torch.zeros(batch, **int64)
        # Scratch buffers; the last column of the grids collects writes of the dead.
        self._agent_range = torch.arange(n, device=device).expand(batch, n)
        self._owner = torch.empty(batch, self._padded_cells + 1, **int64)
        self._best = torch.full((batch, self._padded_cells + 1), -1, **int64)
        self._env_offset = (torch.arange(batch, device=device) * 2 * self._order_cells).view(-1, 1)
        self._row_buffer = torch.empty(batch, n, side, **int64)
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

    def _padded_walls(self, walls: Tensor) -> Tensor:
        """``[B, H*W]`` walls -> ``[B, padded_cells]`` bool with the padding as wall."""
        pad = self._pad
        grid = walls.view(-1, 1, self.height, self.width).to(torch.uint8)
        grid = torch.nn.functional.pad(grid, (pad, pad, pad, pad), value=1)
        return grid.view(walls.shape[0], -1).bool()

    def _reset(self, tensordict: TensorDictBase | None, **kwargs) -> TensorDictBase:
        mask = self.reset_mask(tensordict)
        walls, pos = self._draw_start()
        padded = self._padded_walls(walls)
        batch = self.num_envs
        template = torch.cat(
            [torch.where(padded, -2, -1), torch.full((batch, 1), -2, device=self.device)], 1
        )
        zero_rows = torch.zeros(batch, self._order_cells - self._padded_cells, device=self.device)
        wall_bits = torch.cat([padded.to(torch.uint8), zero_rows.to(torch.uint8)], 1).repeat(1, 2)
        cell = (pos[..., 0] + self._pad) * self._padded_width + pos[..., 1] + self._pad
        facing = torch.where(self._is_blue, FACING_WEST, FACING_EAST).expand_as(self._facing)
        keep_env = ~mask.view(-1, 1)
        self._owner_template = torch.where(keep_env, self._owner_template, template)
        self._wall_bits = torch.where(keep_env, self._wall_bits, wall_bits)
        self._cell = torch.where(keep_env, self._cell, cell)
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
        alive, cell = self._alive, self._cell
        dead_slot = self._padded_cells
        # owner: index of the living agent in each cell, -1 floor, -2 wall or outside.
        owner = self._owner.copy_(self._owner_template)
        owner.scatter_(1, torch.where(alive, cell, dead_slot), self._agent_range)

        # 1. Shots, on the positions at the start of the step.
        target = owner.gather(1, cell + self._facing_step[self._facing])
        shoots = alive & (action == SHOOT)
        hit = shoots & (target >= self._opponent_first) & (target < self._opponent_last)
        hits = torch.zeros(self.num_envs, self.n_agents + 1, dtype=torch.int64, device=self.device)
        hits.scatter_add_(1, torch.where(hit, target, self.n_agents), hit.long())
        hits = hits[:, : self.n_agents]
        hp = self._hp - hits
        died = alive & (hp <= 0)
        killed = hit & died.gather(1, target.clamp(min=0))
        rewards = self.rewards
        shot_reward = torch.where(
            hit, rewards.attack_hit + killed * rewards.kill, rewards.attack_miss
        )
        reward = (
            alive * rewards.step
            + shoots * shot_reward
            + hits * rewards.attacked
            + died * rewards.death
        )

        # 2. The dead leave the grid.
        alive = alive & ~died
        owner.scatter_(1, torch.where(died, cell, dead_slot), -1)
        self._hp = hp.clamp_(min=0)
        self._alive = alive

        # 3. Moves of the living: into floor that was free at the start of the step; one
        # random winner per contested cell (unique priorities: random draw, index tiebreak).
        destination = cell + self._action_step[action]
        wants = alive & (owner.gather(1, destination) == -1)
        draws = torch.randint(0, 1 << 40, wants.shape, generator=self.generator, device=self.device)
        priority = torch.where(wants, draws * self.n_agents + self._agent_range, -1)
        best = self._best.scatter_reduce_(
            1, torch.where(wants, destination, dead_slot), priority, reduce="amax"
        )
        moved = wants & (best.gather(1, destination) == priority)
        best.scatter_(1, destination, -1)
        self._cell = torch.where(moved, destination, cell)
        self._facing = (self._facing + self._action_turn[action] * alive) & 3
        self._last_action = torch.where(self._alive | died, action, self._last_action)
        self._steps += 1

        counts = alive.float() @ self._team_onehot
        terminated = (counts == 0).any(-1, keepdim=True)
        truncated = (self._steps >= self.max_steps).unsqueeze(-1) & ~terminated
        return self._output(terminated, truncated, reward, counts)

    # ------------------------------------------------------------------ outputs
    def _views(self) -> Tensor:
        """``[B, N, 8, S, S]`` uint8 views of every agent (zeros for the dead)."""
        batch, n = self.num_envs, self.n_agents
        alive, cell = self._alive, self._cell
        state = torch.where(alive, self._facing * 2 + (self._hp < self.max_hp), 8)
        code = self._code[state, self._agent_index]  # [B, N, order]
        order_cell = cell.unsqueeze(-1) + self._order_starts
        cells = self._wall_bits.scatter_add(1, order_cell.view(batch, -1), code.view(batch, -1))
        corner = torch.where(alive, cell + self._corner_shift, self._zero_corner)
        corner = corner + self._order_offset + self._env_offset
        # Every window row is a run of S bytes: read them as rows of an overlapping strided
        # view of the flat grid (one index per window row, not per cell).
        side = 2 * self.view_radius + 1
        flat = cells.view(-1)
        runs = flat.as_strided((flat.numel() - side + 1, side), (1, 1))
        row_start = torch.add(corner.unsqueeze(-1), self._row_offsets, out=self._row_buffer)
        bits = torch.index_select(runs, 0, row_start.view(-1), out=self._bits_buffer)
        bits = bits.view(batch, n, 1, -1)
        # Unpack: bit c -> channel c (values 0 or 2^c, then clamped to 0/1), in one broadcast
        # written straight into the output.
        views = torch.empty(
            batch, n, N_CHANNELS, side * side, dtype=torch.uint8, device=self.device
        )
        torch.bitwise_and(bits, self._channel_masks, out=views)
        return views.clamp_(max=1).view(batch, n, N_CHANNELS, side, side)

    def _features(self) -> Tensor:
        """``[B, N, 13]`` float features (zeros for the dead)."""
        row = (self._facing * (N_ACTIONS + 1) + self._last_action) * (self.max_hp + 1) + self._hp
        row = torch.where(self._alive, row, self._dead_feature_row)
        features = self._feature_table[row]
        features[..., -1] = self._agent_id * self._alive
        return features

    def _output(
        self,
        terminated: Tensor,
        truncated: Tensor,
        reward: Tensor | None,
        counts: Tensor | None = None,
    ) -> TensorDictBase:
        """The step/reset TensorDict; ``counts`` ``[B, 2]`` = living red, blue."""
        alive = self._alive
        if counts is None:
            counts = alive.float() @ self._team_onehot
        done = terminated | truncated
        lead = counts[:, 0] - counts[:, 1]
        winner = ((lead > 0).float() + 2 * (lead < 0).float()) * done.view(-1)
        agent_terminated = ~alive | terminated
        agent_truncated = alive & truncated
        per_agent = {
            "observation": self._views(),
            "features": self._features(),
            "alive": alive,
            "done": (agent_terminated | agent_truncated).unsqueeze(-1),
            "terminated": agent_terminated.unsqueeze(-1),
            "truncated": agent_truncated.unsqueeze(-1),
        }
        if reward is not None:
            per_agent["reward"] = reward.unsqueeze(-1)
        sizes = [self.n_red, self.n_blue]
        split = {key: value.split(sizes, dim=1) for key, value in per_agent.items()}
        out = {
            "done": done,
            "terminated": terminated,
            "truncated": truncated,
            "n_alive_red": counts[:, 0],
            "n_alive_blue": counts[:, 1],
            "winner": winner,
        }
        # _new_unsafe skips re-validating shapes and devices that are correct by
        # construction (a validated TensorDict costs ~0.1 ms per step here).
        for index, (group, size) in enumerate(zip(("red", "blue"), sizes, strict=True)):
            out[group] = TensorDict._new_unsafe(
                {key: parts[index] for key, parts in split.items()},
                batch_size=torch.Size([self.num_envs, size]),
                device=self.device,
            )
        return TensorDict._new_unsafe(out, batch_size=self.batch_size, device=self.device)

    # ------------------------------------------------------------------ misc
    @property
    def positions(self) -> Tensor:
        """(row, col) of every agent, ``[B, N, 2]`` int64 (red agents first, then blue; the
        dead keep the cell where they died)."""
        pad, width = self._pad, self._padded_width
        return torch.stack([self._cell // width - pad, self._cell % width - pad], dim=-1)

    def snapshot(self) -> dict[str, Tensor]:
        """Copies of the state: ``pos`` ``[B, N, 2]`` (row, col), ``facing``, ``hp``, ``alive``
        ``[B, N]`` (red agents first, then blue) and ``walls`` ``[B, H, W]``."""
        pad, width = self._pad, self._padded_width
        pos = self.positions
        grid = self._owner_template[:, : self._padded_cells] == -2
        grid = grid.view(-1, self.height + 2 * pad, width)
        return {
            "pos": pos,
            "facing": self._facing.clone(),
            "hp": self._hp.clone(),
            "alive": self._alive.clone(),
            "walls": grid[:, pad : pad + self.height, pad : pad + self.width].clone(),
        }

    def render(self, env_index: int = 0, cell: int | None = None):
        """RGB frame ``[H*cell, W*cell, 3]`` uint8 of sub-env ``env_index`` (see render.py)."""
        from .render import draw_grid

        if not 0 <= env_index < self.num_envs:
            raise ValueError(f"env_index must be in [0, {self.num_envs}), got {env_index}.")
        state = self.snapshot()
        return draw_grid(
            walls=state["walls"][env_index].cpu().numpy(),
            landmarks=[],
            positions=state["pos"][env_index].cpu().numpy(),
            teams=self._is_blue.long().cpu().numpy(),
            committed=None,
            alive=state["alive"][env_index].cpu().numpy(),
            facing=state["facing"][env_index].cpu().numpy(),
            hp=(state["hp"][env_index].float() / self.max_hp).cpu().numpy(),
            cell=cell,
        )
