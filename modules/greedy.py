"""The ``greedy`` formation bot: a fixed yardstick that learns nothing.

Per agent, from its own observation only (``(group, "observation")`` uint8
``[*B, n, C, 2k+1, 2k+1]``, channel 0 walls, 1 own-team agents, 2 free own-team landmarks,
then ``n_teams - 1`` planes of other teams' agents, as :class:`~phalanx.envs.formation.FormationEnv`
lays them out; a history frame after them is ignored):

1. standing on a free own landmark: stay (0), which commits;
2. else, a free own landmark in view that no agent stands on: step toward the nearest one
   (Manhattan distance; ties broken by a seeded draw), along the axis with the longer way
   first, along the other one when the first step is blocked by a wall or an agent;
   With ``reachable_only=True`` a landmark counts only when a path to it lies inside the view
   (4-connected cells free of walls and agents, :func:`reachable_in_view`): one behind a wall
   of committed agents, that only a long way round can reach, is treated as not seen;
3. else explore: keep the last move (read from ``(group, "features")[..., :5]``, the one-hot
   last action) while it is not blocked, and turn to a random open direction when it is, with
   probability ``turn_probability`` per step, or when no features are given.

Writes ``(group, "action")`` int64 ``[*B, n]`` (0 stay, 1 up, 2 down, 3 left, 4 right).

Also here: :class:`EmptyViewExplorer`, which hands a learned policy's agents with nothing to go
for in view to the exploring walk (``algo.exploration.empty_view``), and :class:`ViewMemory`,
each agent's memory of its episode that the walk plans through (``empty_view=search``).
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import Tensor

#: root entries a :class:`ViewMemory` reads: episode starts (0) and the grid's size.
GRID_KEYS = ("episode_step", "grid_height", "grid_width")
#: (d_row, d_col) of the four moves 1 up, 2 down, 3 left, 4 right.
_STEPS = ((-1, 0), (1, 0), (0, -1), (0, 1))


def _dilate(cells: Tensor) -> Tensor:
    """``cells`` ``[m, H, W]`` bool grown by one 4-neighbour step."""
    grown = cells.clone()
    grown[:, 1:] |= cells[:, :-1]
    grown[:, :-1] |= cells[:, 1:]
    grown[:, :, 1:] |= cells[:, :, :-1]
    grown[:, :, :-1] |= cells[:, :, 1:]
    return grown


def reachable_in_view(passable: Tensor, side: int) -> Tensor:
    """Cells ``[m, side*side]`` the centre agent can walk to inside its view: a flood fill from
    the centre over the 4-connected ``passable`` cells ``[m, side*side]`` (the centre counts
    as passable). One dilation per step of path length, at most ``side * side`` of them."""
    m, centre = passable.shape[0], side * side // 2
    passable = passable.view(m, side, side).clone()
    passable.view(m, -1)[:, centre] = True
    reached = torch.zeros_like(passable)
    reached.view(m, -1)[:, centre] = True
    for _ in range(side * side):
        grown = _dilate(reached) & passable
        if torch.equal(grown, reached):
            break
        reached = grown
    return reached.view(m, -1)


class GreedyFormationPolicy(TensorDictModuleBase):
    """Walk to the nearest visible free landmark, commit on arrival, else explore.

    Args:
        group: the env group whose agents it drives (e.g. ``"team0"``).
        view_radius: ``k`` of the observations (``[*B, n, C, 2k+1, 2k+1]``).
        n_teams: teams in the env (tells which planes hold other teams' agents).
        turn_probability: chance per step that an exploring agent picks a new direction.
        reachable_only: count only the landmarks a path inside the view leads to (rule 2).
        seed: seed of the policy's own generator (ties and exploration).
    """

    def __init__(
        self,
        *,
        group: str,
        view_radius: int,
        n_teams: int = 1,
        turn_probability: float = 0.05,
        reachable_only: bool = False,
        seed: int | None = 0,
    ) -> None:
        super().__init__()
        if view_radius < 1:
            raise ValueError(f"GreedyFormationPolicy needs view_radius >= 1, got {view_radius}.")
        if n_teams < 1:
            raise ValueError(f"n_teams must be >= 1, got {n_teams}.")
        self.group = group
        self.view_radius = view_radius
        self.n_teams = n_teams
        self.turn_probability = float(turn_probability)
        self.reachable_only = bool(reachable_only)
        self.seed = 0 if seed is None else int(seed)
        self.in_keys = [(group, "observation"), (group, "features")]
        self.out_keys = [(group, "action")]
        self._generators: dict[torch.device, torch.Generator] = {}
        side = 2 * view_radius + 1
        span = torch.arange(side) - view_radius
        self.register_buffer("_d_row", span.view(-1, 1).expand(side, side).reshape(-1), False)
        self.register_buffer("_d_col", span.view(1, -1).expand(side, side).reshape(-1), False)
        neighbours = [(view_radius + dr) * side + view_radius + dc for dr, dc in _STEPS]
        self.register_buffer("_neighbours", torch.tensor(neighbours), False)

    @classmethod
    def from_env(cls, env, group: str, seed: int | None = 0, **kwargs) -> GreedyFormationPolicy:
        """Policy for ``group`` of a :class:`~phalanx.envs.formation.FormationEnv`-like env."""
        return cls(
            group=group,
            view_radius=env.view_radius,
            n_teams=getattr(env, "n_teams", 1),
            seed=seed,
            **kwargs,
        )

    def _generator(self, device: torch.device) -> torch.Generator:
        if device not in self._generators:
            self._generators[device] = torch.Generator(device=device).manual_seed(self.seed)
        return self._generators[device]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        obs = tensordict.get((self.group, "observation"))
        side = 2 * self.view_radius + 1
        channels = 2 + self.n_teams
        if obs.dim() < 4 or obs.shape[-2:] != (side, side) or obs.shape[-3] < channels:
            raise ValueError(
                f"({self.group!r}, 'observation') must be [*B, n, C>={channels}, {side}, {side}] "
                f"for view_radius={self.view_radius}, n_teams={self.n_teams}; got "
                f"{tuple(obs.shape)}."
            )
        features = tensordict.get((self.group, "features"), None)
        last = None if features is None else features[..., :5].argmax(-1).reshape(-1)
        action = self.act(obs.reshape(-1, *obs.shape[-3:]), last)
        tensordict.set((self.group, "action"), action.view(obs.shape[:-3]))
        return tensordict

    def act(self, obs: Tensor, last_action: Tensor | None = None) -> Tensor:
        """Actions ``[m]`` for ``m`` flat observations ``[m, C, S, S]``."""
        generator = self._generator(obs.device)
        targets, open_step, on_landmark = self._read(obs)
        toward = self._toward(targets, open_step, generator)
        action = torch.where(toward.ne(0), toward, self._explore(open_step, last_action, generator))
        return torch.where(on_landmark, 0, action)

    def explore_empty(
        self, obs: Tensor, last_action: Tensor | None, generator: torch.Generator | None = None
    ) -> tuple[Tensor, Tensor]:
        """``(empty, action)`` ``[m]``: whether an agent neither stands on nor sees a free own
        landmark, and the exploring move it would make (step 3 of the module docstring;
        ``generator=None`` draws from torch's global generator)."""
        targets, open_step, on_landmark = self._read(obs)
        empty = ~targets.any(1) & ~on_landmark
        return empty, self._explore(open_step, last_action, generator)

    def planes(self, obs: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """Walls, agents of any team and free own landmarks, each ``[m, S*S]`` bool, of flat
        observations ``[m, C, S, S]``."""
        m, side = obs.shape[0], 2 * self.view_radius + 1
        flat = obs[:, : 2 + self.n_teams].reshape(m, -1, side * side).bool()
        agents = flat[:, [1, *range(3, 2 + self.n_teams)]].any(1)
        return flat[:, 0], agents, flat[:, 2]

    def open_moves(self, walls: Tensor, agents: Tensor) -> Tensor:
        """Open moves ``[m, 4]`` (up, down, left, right) of the centre agents of views whose
        ``walls`` and ``agents`` planes are ``[m, S*S]`` bool."""
        return ~(walls | agents)[:, self._neighbours.to(walls.device)]

    def _read(self, obs: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """Free target cells ``[m, S*S]``, open moves ``[m, 4]`` and standing on a free
        landmark ``[m]`` of flat observations ``[m, C, S, S]``."""
        side = 2 * self.view_radius + 1
        walls, agents, landmarks = self.planes(obs)
        open_step = self.open_moves(walls, agents)
        on_landmark = landmarks[:, self.view_radius * side + self.view_radius]
        targets = landmarks & ~agents
        if self.reachable_only:
            targets &= reachable_in_view(~(walls | agents), side)
        return targets, open_step, on_landmark

    def _toward(self, targets: Tensor, open_step: Tensor, generator: torch.Generator) -> Tensor:
        """First step ``[m]`` (1-4) toward the nearest of ``targets`` ``[m, S*S]``, 0 if none
        or if both useful steps are blocked (``open_step`` ``[m, 4]``: up, down, left, right)."""
        d_row_of, d_col_of = self._d_row.to(targets.device), self._d_col.to(targets.device)
        noise = torch.rand(targets.shape, generator=generator, device=targets.device)
        distance = torch.where(targets, d_row_of.abs() + d_col_of.abs() + noise, torch.inf)
        nearest = distance.argmin(1)
        d_row, d_col = d_row_of[nearest], d_col_of[nearest]
        vertical, horizontal = torch.where(d_row < 0, 1, 2), torch.where(d_col < 0, 3, 4)
        rows_first = d_row.abs() > d_col.abs()
        first = torch.where(rows_first, vertical, horizontal)
        second = torch.where(rows_first, horizontal, vertical)
        first_open = open_step.gather(1, (first - 1).unsqueeze(1)).squeeze(1)
        second_open = open_step.gather(1, (second - 1).unsqueeze(1)).squeeze(1)
        second_open &= torch.where(rows_first, d_col != 0, d_row != 0)
        toward = torch.where(first_open, first, torch.where(second_open, second, 0))
        return torch.where(targets.any(1), toward, 0)

    def _explore(
        self, open_step: Tensor, last_action: Tensor | None, generator: torch.Generator
    ) -> Tensor:
        m, device = open_step.shape[0], open_step.device
        scores = torch.rand(m, 4, generator=generator, device=device)
        scores = torch.where(open_step, scores, -1.0)
        turn = scores.argmax(1) + 1
        turn = torch.where(open_step.any(1), turn, 0)
        if last_action is None:
            return turn
        moving = last_action.ge(1)
        keep_open = open_step.gather(1, (last_action.clamp_min(1) - 1).unsqueeze(1)).squeeze(1)
        keep = moving & keep_open
        keep &= torch.rand(m, generator=generator, device=device) >= self.turn_probability
        return torch.where(keep, last_action, turn)


class ViewMemory(torch.nn.Module):
    """What every agent has seen in its episode, on a map of the grid, and a planner over it
    (``algo.exploration.empty_view=search``).

    Each agent keeps three boolean maps of the grid, padded by the view radius ``k`` so that a
    view always fits (``[M, H + 2k, W + 2k]`` for ``M`` agents): cells it has seen, cells that
    were blocked (a wall or an agent) when it last saw them, and free own landmarks as it last
    saw them. :meth:`update` writes the current views at the agents' positions and forgets the
    agents whose episode starts; :meth:`steps` plans, for the agents asked, the first move of a
    shortest path through the cells they remember as open (never-seen cells count as open) to
    the nearest remembered free landmark or never-seen cell: a breadth-first search from those
    goals, one 4-neighbour dilation per step of path length, for all those agents at once. The
    agents share nothing: each plans on its own memory (thesis 5.4: non-oblivious agents that
    remember the pattern they saw). The grid size comes with every update, so one policy can
    play envs of any size (training on 24x24, evaluating on 40x40).

    Args:
        view_radius: ``k`` of the views (``[M, 2k+1, 2k+1]``).
    """

    def __init__(self, *, view_radius: int) -> None:
        super().__init__()
        if view_radius < 1:
            raise ValueError(f"ViewMemory needs view_radius >= 1, got {view_radius}.")
        self.view_radius = view_radius
        self.register_buffer("_span", torch.arange(2 * view_radius + 1), False)
        #: seen, blocked, landmarks ``[3, M, H + 2k, W + 2k]`` (see :meth:`allocate`).
        self.maps: Tensor | None = None
        self._inside: Tensor | None = None
        self._offsets: Tensor | None = None

    def allocate(self, agents: int, height: int, width: int, device: torch.device) -> None:
        """Empty memories of ``agents`` agents on a ``height x width`` grid."""
        k = self.view_radius
        inside = torch.zeros(height + 2 * k, width + 2 * k, dtype=torch.bool, device=device)
        inside[k : k + height, k : k + width] = True
        padded_width = width + 2 * k
        self._inside = inside
        self._offsets = torch.tensor([-padded_width, padded_width, -1, 1], device=device)
        self.maps = inside.new_zeros(3, agents, *inside.shape)

    def update(
        self,
        fresh: Tensor,
        positions: Tensor,
        walls: Tensor,
        agents: Tensor,
        landmarks: Tensor,
        grid: tuple[int, int],
    ) -> None:
        """Forget the agents ``fresh`` ``[M]`` (bool: their episode starts), then write the
        views (``walls``, ``agents``, free own ``landmarks``: ``[M, S*S]`` bool) seen from
        ``positions`` ``[M, 2]`` (row, col) on a grid of ``grid`` (height, width) cells."""
        m, side, k = positions.shape[0], 2 * self.view_radius + 1, self.view_radius
        shape = (3, m, grid[0] + 2 * k, grid[1] + 2 * k)
        if self.maps is None or self.maps.shape != shape or self.maps.device != positions.device:
            self.allocate(m, *grid, positions.device)
        else:
            self.maps[:, fresh] = False
        rows = (positions[:, 0].view(m, 1, 1) + self._span.view(1, side, 1)).expand(m, side, side)
        cols = (positions[:, 1].view(m, 1, 1) + self._span.view(1, 1, side)).expand(m, side, side)
        index = torch.arange(m, device=positions.device).view(m, 1, 1).expand(m, side, side)
        blocked = (walls | agents).view(m, side, side).clone()
        blocked[:, k, k] = False  # the agent itself
        seen, was_blocked, marks = self.maps
        seen[index, rows, cols] = True
        was_blocked[index, rows, cols] = blocked
        marks[index, rows, cols] = (landmarks & ~agents).view(m, side, side)

    def steps(self, agents: Tensor, positions: Tensor, open_step: Tensor) -> Tensor:
        """First moves ``[m]`` (1-4; 0 where no remembered path leads to a goal) of the agents
        ``agents`` ``[m]`` (indices into the memory), at ``positions`` ``[m, 2]``, whose
        moves ``open_step`` ``[m, 4]`` (up, down, left, right) are open now.

        The search of an agent stops as soon as it reaches the agent (or stops growing), and
        the agents still searching are packed together, so one long path does not keep the
        others' searches running."""
        m, device = agents.shape[0], agents.device
        if m == 0:
            return agents.new_zeros(0)
        seen, was_blocked, marks = (plane[agents] for plane in self.maps)
        height, width = self._inside.shape
        passable = (self._inside & ~(seen & was_blocked)).view(m, -1)
        reached = (self._inside & (~seen | marks)).view(m, -1) & passable
        k = self.view_radius
        own = ((positions[:, 0] + k) * width + positions[:, 1] + k).unsqueeze(1)
        around = own + self._offsets.view(1, 4)
        own_distance = torch.full((m,), -1.0, device=device)
        around_distance = torch.full((m, 4), torch.inf, device=device)
        distance = torch.zeros(reached.shape, dtype=torch.int32, device=device)
        rows = torch.arange(m, device=device)
        while rows.numel():
            arrived = reached.gather(1, own).squeeze(1)
            if arrived.any():
                done = rows[arrived]
                own_distance[done] = distance[arrived].gather(1, own[arrived]).squeeze(1).float()
                near = distance[arrived].gather(1, around[arrived]).float()
                around_distance[done] = torch.where(
                    reached[arrived].gather(1, around[arrived]), near, torch.inf
                )
            distance += ~reached
            grown = _dilate(reached.view(-1, height, width)).view(reached.shape) & passable
            keep = ~arrived & (grown != reached).any(1)
            reached = grown
            if not keep.all():
                rows, reached, passable, distance = (
                    rows[keep],
                    reached[keep],
                    passable[keep],
                    distance[keep],
                )
                own, around = own[keep], around[keep]
        usable = around_distance.isfinite() & open_step
        noise = torch.rand(m, 4, device=device)
        score = torch.where(usable, around_distance + noise, torch.inf)
        best, move = score.min(1)
        return torch.where(own_distance.ge(0) & (best < own_distance), move + 1, 0)


def view_memory(env) -> ViewMemory:
    """A :class:`ViewMemory` for the views of a :class:`~phalanx.envs.formation.FormationEnv`-like
    ``env`` (one that writes the root ``episode_step``, ``grid_height`` and ``grid_width``)."""
    missing = [key for key in GRID_KEYS if key not in env.observation_spec]
    if missing:
        raise ValueError(
            f"{type(env).__name__} writes no root {missing[0]!r}; the view memory "
            "(exploration.empty_view=search, greedy search=true) needs a formation env."
        )
    return ViewMemory(view_radius=env.view_radius)


class EmptyViewExplorer(TensorDictModuleBase):
    """A formation policy whose agents explore when their view holds no free own landmark.

    Runs ``policy`` (e.g. a learned Q-policy), then, for every agent that neither stands on nor
    sees a free landmark of its team (with ``reachable_only``: none that a path inside the view
    leads to), replaces the action by the greedy bot's exploring move
    (keep the last move while it is open, turn to a random open direction when blocked or with
    probability ``turn_probability``), drawn from torch's global generator (so evaluations
    seeded by :func:`phalanx.evaluation.seeded_evaluation` and checkpoints' RNG states cover it).
    Agents that see a free landmark keep ``policy``'s action. ``algo.exploration.empty_view``.

    With a ``memory`` (:class:`ViewMemory`, ``empty_view=search``), exploring agents first
    follow a shortest path through what they remember of the episode to the nearest remembered
    free landmark or never-seen cell, and take the exploring move only where none is left. It
    reads the agents' positions from their features (``row / H``, ``col / W``), the grid's
    size from the root ``grid_height`` and ``grid_width``, and episode starts from the root
    ``episode_step``.
    """

    def __init__(
        self,
        policy: TensorDictModuleBase,
        *,
        group: str,
        view_radius: int,
        n_teams: int = 1,
        turn_probability: float = 0.05,
        reachable_only: bool = False,
        memory: ViewMemory | None = None,
    ) -> None:
        super().__init__()
        self.policy, self.group, self.memory = policy, group, memory
        self.rules = GreedyFormationPolicy(
            group=group,
            view_radius=view_radius,
            n_teams=n_teams,
            turn_probability=turn_probability,
            reachable_only=reachable_only,
        )
        in_keys = [*policy.in_keys, *self.rules.in_keys]
        if memory is not None:
            in_keys.extend(GRID_KEYS)
        self.in_keys = list(dict.fromkeys(in_keys))
        self.out_keys = list(policy.out_keys)

    @property
    def _generators(self) -> dict[torch.device, torch.Generator]:
        """The wrapped policy's generators when it is a bot (``algo=greedy search=true``), so
        that checkpoints and seeded evaluations cover them; none for a learned policy."""
        return getattr(self.policy, "_generators", {})

    def _generator(self, device: torch.device) -> torch.Generator:
        return self.policy._generator(device)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict = self.policy(tensordict)
        obs = tensordict.get((self.group, "observation"))
        features = tensordict.get((self.group, "features"))
        last = features[..., :5].argmax(-1).reshape(-1)
        flat_obs = obs.reshape(-1, *obs.shape[-3:])
        empty, explore = self.rules.explore_empty(flat_obs, last)
        if self.memory is not None:
            explore = self._search(tensordict, flat_obs, features, empty, explore)
        action = tensordict.get((self.group, "action"))
        shape = action.shape
        action = torch.where(empty, explore, action.reshape(-1)).reshape(shape)
        tensordict.set((self.group, "action"), action)
        return tensordict

    def _search(
        self,
        tensordict: TensorDictBase,
        flat_obs: Tensor,
        features: Tensor,
        empty: Tensor,
        explore: Tensor,
    ) -> Tensor:
        """``explore`` ``[M]`` with the memory's planned moves where a remembered path leads to
        a goal, after writing the current views into the memory."""
        step = tensordict.get("episode_step")
        group_shape = features.shape[:-1]
        fresh = step.reshape(*step.shape, *(1,) * (len(group_shape) - step.dim()))
        fresh = fresh.eq(0).expand(group_shape).reshape(-1)
        grid = (
            int(tensordict.get("grid_height").reshape(-1)[0]),
            int(tensordict.get("grid_width").reshape(-1)[0]),
        )
        positions = (features[..., 6:8] * features.new_tensor(grid)).round().long().reshape(-1, 2)
        walls, agents, landmarks = self.rules.planes(flat_obs)
        self.memory.update(fresh, positions, walls, agents, landmarks, grid)
        planners = empty.nonzero().squeeze(1)
        open_step = self.rules.open_moves(walls[planners], agents[planners])
        planned = self.memory.steps(planners, positions[planners], open_step)
        planned_all = torch.zeros_like(explore)
        planned_all[planners] = planned
        return torch.where(planned_all.ne(0), planned_all, explore)
