"""Assists: hand-written rules that take over some agents' moves from any group's policy.

An assist is not a learner: it wraps the policy of a group (a learned Q-policy, MADDPG's
actors, the random policy or a bot alike) at training and evaluation, chosen by the root
``assist`` key (default ``none``) and named beside every number it helps. Formation envs only
(they read the views' planes, :class:`~phalanx.envs.formation.FormationEnv`):

- ``explore``: an agent that neither stands on nor sees a free landmark of its team takes the
  greedy bot's exploring move (:class:`EmptyViewExplorer`);
- ``explore_unreachable``: also one whose visible free landmarks no path inside its view
  reaches (behind a wall of committed agents, say);
- ``search``: as ``explore_unreachable``, but such an agent first walks the shortest path
  through its own memory of the episode (:class:`ViewMemory`) to the nearest remembered free
  landmark or never-seen cell.

Use::

    policy = make_assist(learner.policy(explore=False), kind="search", env=env, group="team0")
"""

from __future__ import annotations

import torch
from phalanx.modules.greedy import GreedyFormationPolicy, dilate
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import Tensor

#: values of the root ``assist`` key.
ASSISTS = ("none", "explore", "explore_unreachable", "search")
#: root entries a :class:`ViewMemory` reads: episode starts (0) and the grid's size.
GRID_KEYS = ("episode_step", "grid_height", "grid_width")


def make_assist(
    policy: TensorDictModuleBase, *, kind: str, env, group: str
) -> TensorDictModuleBase:
    """``policy`` of ``group`` with the assist ``kind`` (``none`` returns it as it is)."""
    if kind not in ASSISTS:
        raise ValueError(f"assist must be one of {ASSISTS}, got {kind!r}.")
    if kind == "none":
        return policy
    if "coverage" not in env.observation_spec:
        raise ValueError(
            f"assist={kind} needs a formation env (it reads the free-landmark plane of the "
            "views); use assist=none."
        )
    return EmptyViewExplorer(
        policy,
        group=group,
        view_radius=env.view_radius,
        n_teams=getattr(env, "n_teams", 1),
        reachable_only=kind != "explore",
        memory=view_memory(env) if kind == "search" else None,
    )


class ViewMemory(torch.nn.Module):
    """What every agent has seen in its episode, on a map of the grid, and a planner over it
    (``assist=search``).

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
            grown = dilate(reached.view(-1, height, width)).view(reached.shape) & passable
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
            "(assist=search) needs a formation env."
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
    It reads the agents' ``(group, "last_action")`` beside their views.
    Agents that see a free landmark keep ``policy``'s action (``assist=explore``;
    ``explore_unreachable`` with ``reachable_only``).

    With a ``memory`` (:class:`ViewMemory`, ``assist=search``), exploring agents first
    follow a shortest path through what they remember of the episode to the nearest remembered
    free landmark or never-seen cell, and take the exploring move only where none is left. It
    reads the agents' ``(group, "position")``, the grid's size from the root ``grid_height``
    and ``grid_width``, and episode starts from the root ``episode_step``.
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
        in_keys = [*policy.in_keys, (group, "observation"), (group, "last_action")]
        if memory is not None:
            in_keys.extend([(group, "position"), *GRID_KEYS])
        self.in_keys = list(dict.fromkeys(in_keys))
        self.out_keys = list(policy.out_keys)

    @property
    def _generators(self) -> dict[torch.device, torch.Generator]:
        """The wrapped policy's generators when it is a bot (``algo=greedy assist=search``), so
        that checkpoints and seeded evaluations cover them; none for a learned policy."""
        return getattr(self.policy, "_generators", {})

    def _generator(self, device: torch.device) -> torch.Generator:
        return self.policy._generator(device)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict = self.policy(tensordict)
        obs = tensordict.get((self.group, "observation"))
        last = tensordict.get((self.group, "last_action")).reshape(-1)
        flat_obs = obs.reshape(-1, *obs.shape[-3:])
        empty, explore = self.rules.explore_empty(flat_obs, last)
        if self.memory is not None:
            explore = self._search(tensordict, flat_obs, empty, explore)
        action = tensordict.get((self.group, "action"))
        shape = action.shape
        action = torch.where(empty, explore, action.reshape(-1)).reshape(shape)
        tensordict.set((self.group, "action"), action)
        return tensordict

    def _search(
        self, tensordict: TensorDictBase, flat_obs: Tensor, empty: Tensor, explore: Tensor
    ) -> Tensor:
        """``explore`` ``[M]`` with the memory's planned moves where a remembered path leads to
        a goal, after writing the current views into the memory."""
        step = tensordict.get("episode_step")
        positions = tensordict.get((self.group, "position"))
        group_shape = positions.shape[:-1]
        fresh = step.reshape(*step.shape, *(1,) * (len(group_shape) - step.dim()))
        fresh = fresh.eq(0).expand(group_shape).reshape(-1)
        grid = (
            int(tensordict.get("grid_height").reshape(-1)[0]),
            int(tensordict.get("grid_width").reshape(-1)[0]),
        )
        positions = positions.reshape(-1, 2)
        walls, agents, landmarks = self.rules.planes(flat_obs)
        self.memory.update(fresh, positions, walls, agents, landmarks, grid)
        planners = empty.nonzero().squeeze(1)
        open_step = self.rules.open_moves(walls[planners], agents[planners])
        planned = self.memory.steps(planners, positions[planners], open_step)
        planned_all = torch.zeros_like(explore)
        planned_all[planners] = planned
        return torch.where(planned_all.ne(0), planned_all, explore)
