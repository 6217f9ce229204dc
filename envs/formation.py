"""FormationEnv: teams of grid agents form a landmark pattern (thesis chapter 5).

===================  ==========================================================================
Agents               ``n_teams`` groups ``team0``, ``team1``, ... (at most 10); ``n_agents``
                     agents in all (default: one per landmark), split evenly, first teams
                     first. Agents are anonymous and homogeneous.
Observation          ``(team, "observation")`` uint8 ``[B, n, C, 2k+1, 2k+1]`` 0/1 planes
                     centred on the agent: 0 walls/obstacles/outside, 1 own-team agents (self
                     included, committed ones too), 2 free own-team landmarks, then one plane per
                     other team's agents (ascending team index) and, with several teams, one
                     plane of the other teams' free landmarks. ``C = 3`` for one team, else
                     ``n_teams + 3``; ``history=True`` appends the previous frames
                     (``history_frames * C`` planes, newest first).
                     ``(team, "features")`` float ``[B, n, 9]``: last action one-hot (5), last
                     reward, row / H, col / W (0 and 0 with ``position_features=False``),
                     free own landmarks in view / (2k+1)^2.
                     ``(team, "committed")`` bool ``[B, n]``; ``(team, "position")`` int64
                     ``[B, n, 2]`` (row, col) and ``(team, "last_action")`` int64 ``[B, n]``
                     for policies that read them by name (the assists).
Actions              ``(team, "action")`` int64 ``[B, n]``: 0 stay, 1 up, 2 down, 3 left, 4 right.
Rewards              ``(team, "reward")`` ``[B, n, 1]``: +10 on the step an agent commits (it
                     stays on a free landmark of its own team), -0.05 for every step it ends
                     uncommitted, 0 once committed; plus the optional team and approach
                     terms.
Episode end          terminated when every landmark or every agent is committed, truncated at
                     ``max_steps``. Root ``done``/``terminated``/``truncated`` ``[B, 1]``;
                     per agent ``terminated = committed | terminated`` and
                     ``truncated = truncated & ~committed``.
Metrics (root, [B])  ``coverage`` (committed landmarks / landmarks), ``success`` (1.0 on the
                     final step of an episode whose coverage >= ``success_threshold``, else 0.0,
                     also before the end), ``n_committed``; for memory policies also
                     ``episode_step`` (steps taken in the current episode: 0 on the reset
                     output) and ``grid_height``, ``grid_width`` (H and W).
===================  ==========================================================================

Rules: moves are simultaneous (:func:`~phalanx.envs.grid.resolve_moves`):
a move into a wall, the border or a cell occupied at the start of the step fails, and one
seeded-random mover wins a contested free cell. An agent that chooses "stay" (0) on a free
landmark of its own team commits: it gets +10 once, keeps occupying its cell, never moves again
and is done. Further choices:

- The landmark planes show *free* landmarks only: a landmark under a committed agent
  disappears from every view (the agent itself still shows on the agent planes), so a visible
  landmark is always a goal someone can still take.
- Team term: with ``team_reward = c``, on every step each teammate that was not committed at
  the start of the step also gets ``c x`` (landmarks of its team newly covered this step) /
  (landmarks of its team), i.e. ``c`` is what the whole team earns, per agent, for covering all
  of its landmarks. ``c = 0`` (default) is the thesis's reward.
- Approach term: with ``approach_reward = c``, each agent not committed at the start of a step
  also gets ``c x (phi' - phi)``, a potential-based shaping (Ng et al. 1999, with discount 1):
  ``phi = -d / (2k+1)``, ``d`` the Manhattan distance from the agent to the nearest free
  landmark of its team in its view (``2k+1`` when none is in view), and ``phi = 0`` once
  committed. It pays for closing in on a visible landmark and charges for moving away; over an
  episode it adds up to ``c x (phi_end - phi_start)``. ``c = 0`` (default) is the thesis.
- Idle term: with ``idle_reward = c`` (e.g. ``-0.1``), an agent not committed at the start of a
  step that ends it where it started without committing (it stayed off a free landmark of its
  team, or its move failed: a wall, an agent, a lost contest) also gets ``c``. Standing still
  while searching then costs more than walking, whose value the agent cannot see when no
  landmark is in view; it still may wait where waiting pays more than ``c``. ``c = 0``
  (default) is the thesis.
- Memory planes (``memory=True``): each agent keeps its own record of the episode, every cell
  it has seen (in any view of its so far) and what it last saw there. Two planes of the same
  ``S x S`` size (``S = 2k+1``) show it egocentrically and coarse: plane cell ``(i, j)`` stands
  for the block of ``S x S`` grid cells at block offset ``(i - k, j - k)`` from the block
  centred on the agent (which is its view), so the planes reach ``k * S + k`` cells each way.
  The first is 1 where the block holds a grid cell the agent has never seen (cells outside
  the grid count as seen); the second, 1 where it holds a cell the agent last saw as a free
  landmark of its team. They are what an agent could remember, nothing it could not have
  seen; no rule acts on them.
- Landmarks of several teams are split spatially: landmarks sorted in column-major order
  (left to right, then top to bottom), cut into ``n_teams`` runs of near-equal size, so team 0
  gets the left part of the pattern.
- ``shape="random"`` draws a new pattern per sub-env at every reset with exactly
  ``n_landmarks`` landmarks (default: ``n_agents``, else ~3.1 % of the cells, the thesis's 700
  on 150x150). Obstacles (``obstacle_density`` x cells, on cells that are not landmarks) are
  drawn anew at every reset; agents spawn on distinct random non-wall cells anywhere.
- ``layout``: ``#`` wall, ``L`` landmark, ``A`` agent, ``.`` floor; one team; agent index =
  reading order; fixes the grid size and the agents (spawns are the same at every reset). A
  layout without ``L`` takes its landmarks from ``shape`` (off the walls; a random shape then
  has one landmark per layout agent unless ``n_landmarks`` says otherwise).
"""

from __future__ import annotations

import math
import os
import textwrap

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torch import Tensor
from torchrl.data import Bounded, Categorical

from .base import GridEnvBase
from .grid import MOVES_5, random_free_cells, resolve_moves
from .shapes import load_shape, random_landmarks

#: reward of the commit step, and per step for every agent that ends a step uncommitted.
COMMIT_REWARD = 10.0
STEP_REWARD = -0.05
#: default landmark density of random shapes (thesis: up to 700 landmarks on 150x150).
RANDOM_DENSITY = 700 / (150 * 150)
MAX_TEAMS = 10
#: planes appended by ``memory=True``: never-seen cells, remembered free own landmarks.
MEMORY_PLANES = 2
N_FEATURES = 9
LAYOUT_CHARS = "#LA."


def parse_layout(layout: str) -> tuple[Tensor, Tensor, Tensor]:
    """ASCII map -> ``(walls [H, W] bool, landmarks [H, W] bool, agents [n, 2] int64)``.

    Rows are dedented and blank lines at both ends dropped; every row must have the same length.
    """
    lines = textwrap.dedent(layout).strip("\n").splitlines()
    lines = [line.rstrip() for line in lines]
    if not lines or not any(lines):
        raise ValueError("layout is empty.")
    width = len(lines[0])
    for row, line in enumerate(lines):
        if len(line) != width:
            raise ValueError(
                f"layout row {row} has {len(line)} characters, expected {width}: {line!r}."
            )
        for col, char in enumerate(line):
            if char not in LAYOUT_CHARS:
                raise ValueError(
                    f"layout character {char!r} at row {row}, col {col} is not one of "
                    f"'#' wall, 'L' landmark, 'A' agent, '.' floor."
                )
    grid = np.array([list(line) for line in lines])
    agents = torch.from_numpy(np.argwhere(grid == "A")).to(torch.int64)
    return torch.from_numpy(grid == "#"), torch.from_numpy(grid == "L"), agents


def split_evenly(total: int, parts: int) -> list[int]:
    """``total`` items in ``parts`` near-equal runs, the first runs one larger."""
    return [total // parts + (index < total % parts) for index in range(parts)]


def split_landmarks(landmarks: Tensor, counts: list[int]) -> Tensor:
    """Owner team per cell, ``[b, H*W]`` int64 (-1: no landmark), from ``[b, H, W]`` masks.

    Landmarks are taken in column-major order (left to right, then top to bottom) and cut into
    runs of ``counts`` (one per team; they must add up to each mask's landmark count).
    """
    batch, height, width = landmarks.shape
    column_major = landmarks.transpose(1, 2).reshape(batch, -1)
    rank = column_major.cumsum(1) - 1
    ends = torch.tensor(counts, device=landmarks.device).cumsum(0)
    team = torch.bucketize(rank, ends, right=True)
    owner = torch.where(column_major, team, -1)
    return owner.view(batch, width, height).transpose(1, 2).reshape(batch, -1)


class FormationEnv(GridEnvBase):
    """Pattern formation on a grid with ``n_teams`` teams (see the module docstring).

    Args:
        num_envs: batched sub-environments ``B``.
        height, width: grid size (``None`` with a ``layout``, which fixes it).
        n_agents: agents in all teams together; ``None``: one per landmark.
        shape: "random", a name of :data:`~phalanx.envs.shapes.SHAPE_NAMES`, a ``.txt``/``.png``
            path or a bool tensor ``[h, w]`` (see :func:`~phalanx.envs.shapes.load_shape`).
        n_teams: number of teams (1..10), each with its own landmarks.
        view_radius: ``k``; views are ``(2k+1) x (2k+1)``.
        max_steps: truncation horizon.
        obstacle_density: share of cells turned into random walls at every reset.
        layout: ASCII map for scripted scenarios (see :func:`parse_layout`).
        n_landmarks: landmarks of a random shape (default ``n_agents`` or ~3.1 % of cells).
        team_reward: coefficient of the team term (0 = the thesis's reward).
        approach_reward: coefficient of the approach term (0 = the thesis's reward).
        idle_reward: the idle term, per step a searching agent ends where it started without
            committing (0 = the thesis's reward).
        success_threshold: coverage needed at the end of an episode for ``success``.
        history: append the previous frames' planes to the observation (thesis: t and t-1).
        history_frames: frames in that history, newest first (2: the thesis's t and t-1).
        memory: append the two memory planes (see the module docstring).
        position_features: put the agent's own position (row / H, col / W) in its features;
            ``False`` leaves those two entries 0, so an agent knows only what it sees, its
            last action and reward.
        device: torch device of every tensor.
        seed: seed of the env's generator (shapes, obstacles, spawns, contested cells).

    Read-only views of the state (copies): :attr:`positions` ``[B, n, 2]``, :attr:`walls`
    ``[B, H, W]``, :meth:`landmark_maps` ``[T, H, W]``, :attr:`step_count` ``[B]``,
    :attr:`agent_teams` ``[n]``; agents are ordered team by team, as the groups.
    """

    def __init__(
        self,
        *,
        num_envs: int,
        height: int | None = None,
        width: int | None = None,
        n_agents: int | None = None,
        shape: str | os.PathLike | Tensor = "random",
        n_teams: int = 1,
        view_radius: int,
        max_steps: int,
        obstacle_density: float = 0.0,
        layout: str | None = None,
        n_landmarks: int | None = None,
        team_reward: float = 0.0,
        approach_reward: float = 0.0,
        idle_reward: float = 0.0,
        success_threshold: float = 0.85,
        history: bool = False,
        history_frames: int = 2,
        memory: bool = False,
        position_features: bool = True,
        device: torch.device | str = "cpu",
        seed: int | None = None,
    ) -> None:
        _check_options(n_teams, max_steps, obstacle_density, success_threshold)
        _check_finite(
            team_reward=team_reward, approach_reward=approach_reward, idle_reward=idle_reward
        )
        walls, landmarks, spawn = self._parse_world(layout, height, width, shape, n_teams)
        self.height, self.width = walls.shape
        self.n_teams = n_teams
        self.max_steps = max_steps
        self.team_reward = float(team_reward)
        self.approach_reward = float(approach_reward)
        self.idle_reward = float(idle_reward)
        self.success_threshold = float(success_threshold)
        self.history = bool(history)
        if self.history:
            _check_int("history_frames", history_frames, minimum=2, when=" with history=True")
        #: frames stacked in each observation, newest first (1 without history).
        self.n_frames = history_frames if self.history else 1
        self.memory = bool(memory)
        self.position_features = bool(position_features)
        self.obstacle_density = float(obstacle_density)
        self.random_shape = landmarks is None
        cells = self.height * self.width
        if spawn is not None:
            if n_agents is not None and n_agents != spawn.shape[0]:
                raise ValueError(
                    f"n_agents={n_agents} differs from the layout's {spawn.shape[0]} agents."
                )
            n_agents = spawn.shape[0]
        landmarks, total = _count_landmarks(landmarks, walls, n_landmarks, n_agents)
        n_agents = total if n_agents is None else n_agents
        _check_positive_int("n_agents", n_agents)
        landmark_counts = split_evenly(total, n_teams)
        agent_counts = split_evenly(n_agents, n_teams)
        if min(landmark_counts) == 0 or min(agent_counts) == 0:
            raise ValueError(
                f"{n_teams} teams need at least one landmark and one agent each, got "
                f"{total} landmarks and {n_agents} agents."
            )
        self.n_obstacles = round(obstacle_density * cells)
        self._check_room(walls, total, n_agents, spawn)
        self.n_landmarks = total
        self.n_agents = n_agents
        self.landmark_counts = landmark_counts
        self.agent_counts = agent_counts
        self.n_obs_channels = 3 if n_teams == 1 else n_teams + 3
        super().__init__(
            num_envs=num_envs,
            groups={f"team{team}": n for team, n in enumerate(agent_counts)},
            n_channels=self.n_obs_channels * self.n_frames + (MEMORY_PLANES if memory else 0),
            view_radius=view_radius,
            n_features=N_FEATURES,
            n_actions=5,
            flag_key="committed",
            root_metrics=(
                "coverage",
                "success",
                "n_committed",
                "episode_step",
                "grid_height",
                "grid_width",
            ),
            device=device,
            seed=seed,
        )
        self.groups = list(self.group_map)
        self._add_agent_specs()
        self._init_static(walls, landmarks, spawn)
        self._init_state()

    def _add_agent_specs(self) -> None:
        """Each agent's own ``position`` (row, col) and ``last_action``, as named entries for
        the policies that read them (the assists of :mod:`phalanx.modules.assist`)."""
        height, width = self.height, self.width
        for group, n in self._group_sizes.items():
            shape = (self.num_envs, n)
            spec = self.observation_spec[group]
            spec["position"] = Bounded(
                low=0,
                high=max(height, width) - 1,
                shape=(*shape, 2),
                dtype=torch.int64,
                device=self.device,
            )
            spec["last_action"] = Categorical(5, shape=shape, dtype=torch.int64, device=self.device)

    @staticmethod
    def _parse_world(layout, height, width, shape, n_teams):
        """``(walls [H, W], landmarks [H, W] | None (random), spawn [n, 2] | None)``."""
        if layout is None:
            _check_positive_int("height", height)
            _check_positive_int("width", width)
            walls = torch.zeros(height, width, dtype=torch.bool)
            if isinstance(shape, str) and shape == "random":
                return walls, None, None
            return walls, load_shape(shape, height, width), None
        if not isinstance(layout, str):
            raise ValueError(f"layout must be an ASCII map string, got {type(layout).__name__}.")
        walls, landmarks, spawn = parse_layout(layout)
        for name, value, size in (
            ("height", height, walls.shape[0]),
            ("width", width, walls.shape[1]),
        ):
            if value is not None and value != size:
                raise ValueError(f"{name}={value} differs from the layout's {name} {size}.")
        if n_teams != 1:
            raise ValueError(f"a layout holds one team, got n_teams={n_teams}.")
        if spawn.shape[0] == 0:
            raise ValueError("the layout has no agent ('A').")
        if landmarks.any():
            if not (isinstance(shape, str) and shape == "random"):
                raise ValueError(
                    f"give landmarks either as 'L' in the layout or as shape, not both "
                    f"(shape={shape!r})."
                )
            return walls, landmarks, spawn
        if isinstance(shape, str) and shape == "random":
            return walls, None, spawn
        return walls, load_shape(shape, *walls.shape), spawn

    def _check_room(self, walls: Tensor, total: int, n_agents: int, spawn: Tensor | None) -> None:
        open_cells = int((~walls).sum())
        if total > open_cells:
            raise ValueError(
                f"{total} landmarks (env.n_landmarks) do not fit in the {open_cells} free cells."
            )
        if n_agents > open_cells - self.n_obstacles:
            raise ValueError(
                f"n_agents={n_agents} is more than the {open_cells - self.n_obstacles} free cells."
            )
        spare = open_cells - total - (0 if spawn is None else spawn.shape[0])
        if self.n_obstacles > spare:
            raise ValueError(
                f"obstacle_density={self.obstacle_density} asks for {self.n_obstacles} obstacles, "
                f"but only {spare} cells are neither wall, landmark nor agent spawn."
            )

    # ----------------------------------------------------------------------------- set-up

    def _init_static(self, walls: Tensor, landmarks: Tensor | None, spawn: Tensor | None) -> None:
        device, teams, radius = self.device, self.n_teams, self.view_radius
        side = 2 * radius + 1
        self._static_walls = walls.reshape(-1).to(device)
        self._static_owner = None
        if landmarks is not None:
            owner = split_landmarks(landmarks.unsqueeze(0).to(device), self.landmark_counts)
            self._static_owner = owner[0]
        self._spawn = None if spawn is None else (spawn[:, 0] * self.width + spawn[:, 1]).to(device)
        self._team = torch.arange(teams, device=device).repeat_interleave(
            torch.tensor(self.agent_counts, device=device)
        )
        self._team_onehot = torch.nn.functional.one_hot(self._team, teams).float()
        self._team_landmarks = torch.tensor(self.landmark_counts, device=device, dtype=torch.float)
        self._init_bit_tables()
        self._grid_scale = torch.tensor(
            [self.height, self.width], device=device, dtype=torch.float32
        )
        self._padded_width = self.width + 2 * radius
        self._plane_size = (self.height + 2 * radius) * self._padded_width
        self._plane_offset = torch.arange(teams, device=device) * self._plane_size  # [T]
        self._own_plane = self._plane_offset[self._team]  # [n]
        span = torch.arange(side, device=device)
        self._window = (span.view(-1, 1) * self._padded_width + span.view(1, -1)).view(
            1, 1, side, side
        )
        self._moves = MOVES_5.to(device)

    def _init_bit_tables(self) -> None:
        """One packed plane per team: bit c of team j's plane is channel c of j's views (0
        walls, 1 own agents, 2 own free landmarks, 3.. agents of each other team in ascending
        order, last: other teams' free landmarks)."""
        channels, device = self.n_obs_channels, self.device
        self._pack_dtype = torch.uint8 if channels <= 8 else torch.int16
        team = torch.arange(self.n_teams, device=device).view(-1, 1)  # rows: whose bit
        plane = torch.arange(self.n_teams, device=device).view(1, -1)  # cols: in whose plane
        rank_among_others = team - (team > plane).long()
        agent_bit = torch.where(team == plane, 1 << 1, 1 << (3 + rank_among_others))
        landmark_bit = torch.where(team == plane, 1 << 2, 1 << (channels - 1))
        self._agent_bits = agent_bit[self._team].to(self._pack_dtype)  # [n, T]
        self._landmark_bits = landmark_bit.to(self._pack_dtype)  # [T, T]
        self._commit_keep = ~self._landmark_bits[self._team]  # [n, T]
        self._keep_all = ~torch.zeros_like(self._commit_keep)
        self._channel_shift = torch.arange(channels, device=device).to(self._pack_dtype)
        self._channel_shift = self._channel_shift.view(1, 1, -1, 1, 1)

    def _init_state(self) -> None:
        batch, n, device = self.num_envs, self.n_agents, self.device
        cells = self.height * self.width
        side = 2 * self.view_radius + 1
        # Everything starts as wall: the padding stays so, resets paint the interiors.
        self._packed = torch.ones(
            batch, self.n_teams * self._plane_size, dtype=self._pack_dtype, device=device
        )
        self._walls = torch.zeros(batch, cells, dtype=torch.bool, device=device)
        self._owner = torch.full((batch, cells), -1, dtype=torch.int64, device=device)
        self._pos = torch.zeros(batch, n, 2, dtype=torch.int64, device=device)
        self._committed = torch.zeros(batch, n, dtype=torch.bool, device=device)
        self._last_action = torch.zeros(batch, n, dtype=torch.int64, device=device)
        self._last_reward = torch.zeros(batch, n, dtype=torch.float32, device=device)
        self._potential = torch.zeros(batch, n, dtype=torch.float32, device=device)
        offsets = torch.arange(side, device=device) - self.view_radius
        self._view_distance = offsets.abs().view(-1, 1) + offsets.abs().view(1, -1)  # [S, S]
        self._steps = torch.zeros(batch, dtype=torch.int64, device=device)
        self._present = torch.ones(batch, n, dtype=torch.bool, device=device)
        self._window_index = torch.empty(batch, n, side, side, dtype=torch.int64, device=device)
        channels = self.n_obs_channels * self.n_frames
        self._last_obs = torch.zeros(
            batch, n, channels, side, side, dtype=torch.uint8, device=device
        )
        if self.memory:
            self._init_memory()

    def _init_memory(self) -> None:
        """Per-agent maps of the grid padded by ``R = (S*S - 1) / 2`` cells (the planes' reach):
        ``_seen`` (padding counts as seen) and ``_marked`` (last seen as a free own landmark),
        ``[B, n, H + 2R, W + 2R]`` flattened; index tables of the view and of the planes' reach
        around an agent, relative to its cell."""
        batch, n, device, side = self.num_envs, self.n_agents, self.device, self._window.shape[-1]
        reach = (side * side - 1) // 2
        rows, cols = self.height + 2 * reach, self.width + 2 * reach
        outside = torch.ones(rows, cols, dtype=torch.bool, device=device)
        outside[reach : reach + self.height, reach : reach + self.width] = False
        self._memory_reach, self._memory_width = reach, cols
        self._outside = outside.view(1, 1, -1)
        self._seen = outside.view(1, 1, -1).repeat(batch, n, 1)
        self._marked = torch.zeros_like(self._seen)
        view = torch.arange(side, device=device) - self.view_radius
        self._memory_view = (view.view(-1, 1) * cols + view.view(1, -1)).view(-1)  # [S*S]
        span = torch.arange(side * side, device=device) - reach
        self._memory_span = (span.view(-1, 1) * cols + span.view(1, -1)).view(-1)  # [(S*S)^2]

    # ----------------------------------------------------------------------------- reset

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        envs = self.reset_mask(tensordict).nonzero().squeeze(1)
        if envs.numel():
            self._new_episodes(envs)
        frame = self._frame()
        if self.approach_reward:
            self._potential[envs] = self._approach_potential(frame)[envs]
        if self.history:
            fresh = frame[envs].repeat(1, 1, self.n_frames, 1, 1)
            obs = self._last_obs.clone()
            obs[envs] = fresh
        else:
            obs = frame
        self._last_obs = obs
        if self.memory:
            self._seen[envs] = self._outside
            self._marked[envs] = False
            obs = self._with_memory(obs, frame)
        zeros = torch.zeros(self.num_envs, 1, dtype=torch.bool, device=self.device)
        return self._output(obs, None, zeros, zeros, zeros)

    def _new_episodes(self, envs: Tensor) -> None:
        count, cells = envs.numel(), self.height * self.width
        walls = self._static_walls.expand(count, cells)
        if self.random_shape:
            landmarks = random_landmarks(
                count, self.height, self.width, self.n_landmarks,
                blocked=walls, generator=self.generator, device=self.device,
            )  # fmt: skip
            owner = split_landmarks(landmarks, self.landmark_counts)
        else:
            owner = self._static_owner.expand(count, cells)
        if self.n_obstacles:
            room = ~walls & owner.lt(0)
            if self._spawn is not None:
                room = room.clone()
                room[:, self._spawn] = False
            obstacles = random_free_cells(room, self.n_obstacles, self.generator)
            walls = walls.clone().scatter_(1, obstacles, True)
        if self._spawn is not None:
            spawn = self._spawn.expand(count, -1)
        else:
            spawn = random_free_cells(~walls, self.n_agents, self.generator)
        self._walls[envs] = walls
        self._owner[envs] = owner
        self._pos[envs] = torch.stack([spawn // self.width, spawn % self.width], dim=-1)
        self._committed[envs] = False
        self._last_action[envs] = 0
        # out of place: the last step's output carries this tensor as its reward, and a
        # collector resets a finished sub-env before it stores that output
        self._last_reward = self._last_reward.index_fill(0, envs, 0.0)
        self._steps[envs] = 0
        self._paint(envs, walls, owner, spawn)

    def _paint(self, envs: Tensor, walls: Tensor, owner: Tensor, spawn: Tensor) -> None:
        """Rebuild the packed planes of ``envs`` from their walls, owners and agent cells."""
        count, teams = envs.numel(), self.n_teams
        landmarks = self._landmark_bits[owner.clamp_min(0)].transpose(1, 2)  # [count, T, HW]
        bits = torch.where(owner.ge(0).unsqueeze(1), landmarks, 0).to(self._pack_dtype)
        bits |= walls.unsqueeze(1).to(self._pack_dtype)
        cells = spawn.unsqueeze(1).expand(count, teams, -1)  # spawn cells are distinct
        bits.scatter_(2, cells, bits.gather(2, cells) | self._agent_bits.t())
        radius, height, width = self.view_radius, self.height, self.width
        padded = self._packed.view(self.num_envs, teams, height + 2 * radius, self._padded_width)
        interior = padded[:, :, radius : radius + height, radius : radius + width]
        interior[envs] = bits.view(count, teams, height, width)

    # ----------------------------------------------------------------------------- step

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = self._gather_actions(tensordict)
        pos, committed = self._pos, self._committed
        cell = self._padded_cell(pos)
        here = self._packed.gather(1, cell + self._own_plane)
        commit = ~committed & action.eq(0) & ((here >> 2) & 1).bool()
        movable = ~committed & ~commit
        new_pos, _ = resolve_moves(
            pos, self._moves[action], movable, self._walls, self._present,
            self.height, self.width, self.generator,
        )  # fmt: skip
        self._update_planes(cell, self._padded_cell(new_pos), commit)
        now_committed = committed | commit
        reward = torch.where(now_committed, 0.0, STEP_REWARD)
        reward = torch.where(commit, COMMIT_REWARD, reward)
        if self.team_reward:
            gain = (commit.float() @ self._team_onehot) / self._team_landmarks
            reward = reward + self.team_reward * gain[:, self._team] * ~committed
        if self.idle_reward:
            reward = reward + self.idle_reward * (movable & new_pos.eq(pos).all(-1))
        self._pos, self._committed = new_pos, now_committed
        frame = self._frame()
        if self.approach_reward:
            potential = self._approach_potential(frame)
            reward = reward + self.approach_reward * (potential - self._potential) * ~committed
            self._potential = potential
        self._last_action = torch.where(committed, 0, action)
        self._last_reward = reward
        self._steps += 1
        n_committed = now_committed.sum(1)
        terminated = n_committed.eq(self.n_landmarks) | now_committed.all(1)
        truncated = self._steps.ge(self.max_steps) & ~terminated
        obs = (
            torch.cat([frame, self._last_obs[:, :, : -self.n_obs_channels]], 2)
            if self.history
            else frame
        )
        self._last_obs = obs
        if self.memory:
            obs = self._with_memory(obs, frame)
        return self._output(
            obs, reward, terminated.unsqueeze(1), truncated.unsqueeze(1),
            (terminated | truncated).unsqueeze(1),
        )  # fmt: skip

    def _gather_actions(self, tensordict: TensorDictBase) -> Tensor:
        actions = [tensordict.get((group, "action")) for group in self.groups]
        action = actions[0] if len(actions) == 1 else torch.cat(actions, dim=1)
        return action.to(torch.int64).reshape(self.num_envs, self.n_agents)

    def _padded_cell(self, pos: Tensor) -> Tensor:
        radius = self.view_radius
        return (pos[..., 0] + radius) * self._padded_width + pos[..., 1] + radius

    def _update_planes(self, cell: Tensor, new_cell: Tensor, commit: Tensor) -> None:
        """Move every agent's bits from ``cell`` to ``new_cell`` (``[B, n]``, padded, in all
        team planes) and clear the landmark bits under the agents that commit."""
        batch = cell.shape[0]
        packed, agent_bits = self._packed, self._agent_bits.view(1, -1)
        old = (cell.unsqueeze(-1) + self._plane_offset).view(batch, -1)
        new = (new_cell.unsqueeze(-1) + self._plane_offset).view(batch, -1)
        packed.scatter_(1, old, packed.gather(1, old) & ~agent_bits)
        keep = torch.where(commit.unsqueeze(-1), self._commit_keep, self._keep_all)
        packed.scatter_(1, new, (packed.gather(1, new) | agent_bits) & keep.view(batch, -1))

    def _frame(self) -> Tensor:
        """Current planes of every agent, ``[B, n, C, S, S]`` uint8."""
        batch, n = self.num_envs, self.n_agents
        top_left = self._pos[..., 0] * self._padded_width + self._pos[..., 1] + self._own_plane
        torch.add(top_left.view(batch, n, 1, 1), self._window, out=self._window_index)
        side = self._window.shape[-1]
        values = self._packed.gather(1, self._window_index.view(batch, -1))
        values = values.view(batch, n, 1, side, side)
        if self._pack_dtype == torch.uint8:
            frame = torch.empty(
                batch, n, self.n_obs_channels, side, side, dtype=torch.uint8, device=self.device
            )
            torch.bitwise_right_shift(values, self._channel_shift, out=frame)
            return frame.bitwise_and_(1)
        return ((values >> self._channel_shift) & 1).to(torch.uint8)

    def _with_memory(self, obs: Tensor, frame: Tensor) -> Tensor:
        """Record what every agent sees in ``frame`` and append its two memory planes to
        ``obs`` (``[B, n, C, S, S]`` -> ``[B, n, C + 2, S, S]``)."""
        batch, n, side = self.num_envs, self.n_agents, frame.shape[-1]
        reach, cols = self._memory_reach, self._memory_width
        centre = (self._pos[..., 0] + reach) * cols + self._pos[..., 1] + reach  # [B, n]
        view = (centre.unsqueeze(-1) + self._memory_view).view(batch, n, -1)
        self._seen.scatter_(2, view, True)
        self._marked.scatter_(2, view, frame[:, :, 2].reshape(batch, n, -1).bool())
        span = (centre.unsqueeze(-1) + self._memory_span).view(batch, n, -1)
        blocks = (batch, n, side, side, side, side)  # block row, row in it, block col, col
        unseen = ~self._seen.gather(2, span).view(blocks)
        marked = self._marked.gather(2, span).view(blocks)
        planes = torch.stack([unseen.any(-1).any(-2), marked.any(-1).any(-2)], 2)
        return torch.cat([obs, planes.to(torch.uint8)], 2)

    def _approach_potential(self, frame: Tensor) -> Tensor:
        """``phi`` of the approach term, ``[B, n]``: minus the view distance to the nearest
        free own landmark over ``2k+1`` (-1 with none in view), 0 for committed agents."""
        side = frame.shape[-1]
        seen = frame[:, :, 2].bool()
        distance = torch.where(seen, self._view_distance, side).flatten(2).amin(-1)
        return torch.where(self._committed, 0.0, -distance.float() / side)

    def _output(
        self,
        obs: Tensor,
        reward: Tensor | None,
        terminated: Tensor,
        truncated: Tensor,
        done: Tensor,
    ) -> TensorDictBase:
        batch, n = self.num_envs, self.n_agents
        committed = self._committed
        window = obs[:, :, 2].reshape(batch, n, -1)
        landmarks_seen = window.sum(-1, dtype=torch.int32).float() / window.shape[-1]
        features = torch.cat(
            [
                torch.nn.functional.one_hot(self._last_action, 5).float(),
                self._last_reward.unsqueeze(-1),
                self._pos.float() / self._grid_scale * self.position_features,
                landmarks_seen.unsqueeze(-1),
            ],
            dim=-1,
        )
        n_committed = committed.sum(1).float()
        coverage = n_committed / self.n_landmarks
        success = (done.squeeze(1) & coverage.ge(self.success_threshold)).float()
        agent_terminated = committed.unsqueeze(-1) | terminated.unsqueeze(1)
        agent_truncated = ~committed.unsqueeze(-1) & truncated.unsqueeze(1)
        entries = {
            "observation": obs,
            "features": features,
            "position": self._pos.clone(),
            "last_action": self._last_action.clone(),
            "committed": committed.clone(),
            "terminated": agent_terminated.expand(batch, n, 1),
            "truncated": agent_truncated.expand(batch, n, 1),
            "done": (agent_terminated | agent_truncated).expand(batch, n, 1),
        }
        if reward is not None:
            entries["reward"] = reward.unsqueeze(-1)
        out = {
            "done": done,
            "terminated": terminated,
            "truncated": truncated,
            "coverage": coverage,
            "success": success,
            "n_committed": n_committed,
            "episode_step": self._steps.float(),
            "grid_height": self._grid_scale[0].expand(batch).clone(),
            "grid_width": self._grid_scale[1].expand(batch).clone(),
        }
        start = 0
        for group, size in zip(self.groups, self.agent_counts, strict=True):
            part = {key: value[:, start : start + size] for key, value in entries.items()}
            out[group] = TensorDict(part, batch_size=(batch, size), device=self.device)
            start += size
        return TensorDict(out, batch_size=(batch,), device=self.device)

    # ----------------------------------------------------------------------------- views

    @property
    def positions(self) -> Tensor:
        """(row, col) of every agent, ``[B, n_agents, 2]`` int64 (teams in group order)."""
        return self._pos.clone()

    @property
    def step_count(self) -> Tensor:
        """Steps taken in the current episode of every sub-env, ``[B]`` int64."""
        return self._steps.clone()

    @property
    def agent_teams(self) -> Tensor:
        """Team index of every agent, ``[n_agents]`` int64."""
        return self._team.clone()

    @property
    def walls(self) -> Tensor:
        """Walls and obstacles of every sub-env, ``[B, H, W]`` bool."""
        return self._walls.view(self.num_envs, self.height, self.width).clone()

    def landmark_maps(self, env_index: int = 0) -> Tensor:
        """All landmarks of sub-env ``env_index`` per team, ``[T, H, W]`` bool (covered too)."""
        owner = self._owner[env_index].view(self.height, self.width)
        return owner.unsqueeze(0) == torch.arange(self.n_teams, device=self.device).view(-1, 1, 1)

    def render(self, env_index: int = 0) -> np.ndarray:
        """RGB frame ``[H*cell, W*cell, 3]`` uint8 of sub-env ``env_index`` (via ``draw_grid``)."""
        from .render import draw_grid

        if not 0 <= env_index < self.num_envs:
            raise ValueError(f"env_index {env_index} is outside 0..{self.num_envs - 1}.")
        return draw_grid(
            walls=self._walls[env_index].view(self.height, self.width).cpu().numpy(),
            landmarks=list(self.landmark_maps(env_index).cpu().numpy()),
            positions=self._pos[env_index].cpu().numpy(),
            teams=self._team.cpu().numpy(),
            committed=self._committed[env_index].cpu().numpy(),
        )


def _check_options(
    n_teams: int, max_steps: int, obstacle_density: float, success_threshold: float
) -> None:
    if isinstance(n_teams, bool) or not isinstance(n_teams, (int, np.integer)):
        raise ValueError(f"n_teams must be an integer in 1..{MAX_TEAMS}, got {n_teams!r}.")
    if not 1 <= n_teams <= MAX_TEAMS:
        raise ValueError(f"n_teams must be an integer in 1..{MAX_TEAMS}, got {n_teams!r}.")
    _check_positive_int("max_steps", max_steps)
    if not 0.0 <= obstacle_density < 1.0:
        raise ValueError(f"obstacle_density must be in [0, 1), got {obstacle_density}.")
    if not 0.0 <= success_threshold <= 1.0:
        raise ValueError(f"success_threshold must be in [0, 1], got {success_threshold}.")


def _check_finite(**values: float) -> None:
    for name, value in values.items():
        if not math.isfinite(value):
            raise ValueError(f"{name} must be a finite number, got {value}.")


def _count_landmarks(
    landmarks: Tensor | None, walls: Tensor, n_landmarks: int | None, n_agents: int | None
) -> tuple[Tensor | None, int]:
    """Landmarks off the walls and their number; a random shape gets ``n_landmarks``, else
    ``n_agents``, else ~3.1 % of the cells."""
    if landmarks is None:
        total = n_landmarks if n_landmarks is not None else n_agents
        total = max(1, round(RANDOM_DENSITY * walls.numel())) if total is None else total
        _check_positive_int("n_landmarks", total)
        return None, total
    if n_landmarks is not None:
        raise ValueError(
            f"n_landmarks={n_landmarks} only applies to shape='random' without 'L' cells in "
            "the layout."
        )
    landmarks = landmarks & ~walls
    if not landmarks.any():
        raise ValueError("every landmark of the shape lies under a wall.")
    return landmarks, int(landmarks.sum())


def _check_int(name: str, value, *, minimum: int, when: str = "") -> None:
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < minimum:
        wanted = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
        raise ValueError(f"{name} must be {wanted}{when}, got {value!r}.")


def _check_positive_int(name: str, value) -> None:
    _check_int(name, value, minimum=1)
