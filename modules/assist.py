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
from torchrl.data import Composite, Unbounded
from torchrl.envs import TensorDictPrimer

#: values of the root ``assist`` key.
ASSISTS = ("none", "explore", "explore_unreachable", "search")
#: root entries :class:`MemorySearch` reads: the grid's size.
GRID_KEYS = ("grid_height", "grid_width")
#: ``(group, MEMORY_KEY)``: the ``search`` assist's memory, uint8 ``[*B, n, H + 2k, W + 2k]``.
MEMORY_KEY = "assist_memory"
#: bits of a memory cell: seen this episode, blocked and holding a free own landmark when last
#: seen.
SEEN, BLOCKED, LANDMARK = 1, 2, 4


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
    n_teams = getattr(env, "n_teams", 1)
    if kind == "search":
        missing = [key for key in GRID_KEYS if key not in env.observation_spec]
        if missing:
            raise ValueError(
                f"{type(env).__name__} writes no root {missing[0]!r}; the view memory "
                "(assist=search) needs a formation env."
            )
        return MemorySearch(
            policy,
            group=group,
            view_radius=env.view_radius,
            n_agents=len(env.group_map[group]),
            grid=(env.height, env.width),
            n_teams=n_teams,
        )
    return EmptyViewExplorer(
        policy,
        group=group,
        view_radius=env.view_radius,
        n_teams=n_teams,
        reachable_only=kind != "explore",
    )


class ViewMemory(torch.nn.Module):
    """A planner over what every agent has seen in its episode (``assist=search``).

    The memory is data, not module state: a uint8 map per agent of the grid padded by the view
    radius ``k`` so that a view always fits (``[M, H + 2k, W + 2k]`` for ``M`` agents), whose
    bits say that a cell was seen (:data:`SEEN`), was blocked by a wall or an agent when last
    seen (:data:`BLOCKED`), and held a free own landmark when last seen (:data:`LANDMARK`).
    :meth:`update` returns the memory with the agents whose episode starts forgotten and the
    current views written at the agents' positions; :meth:`steps` plans, for the agents asked,
    the first move of a shortest path through the cells they remember as open (never-seen
    cells count as open) to the nearest remembered free landmark or never-seen cell: a
    breadth-first search from those goals, one 4-neighbour dilation per step of path length,
    for all those agents at once. The agents share nothing: each plans on its own memory
    (thesis 5.4: non-oblivious agents that remember the pattern they saw). The grid's size is
    the memory's, so one planner serves envs of any size (training on 24x24, evaluating on
    40x40).

    Args:
        view_radius: ``k`` of the views (``[M, 2k+1, 2k+1]``).
    """

    def __init__(self, *, view_radius: int) -> None:
        super().__init__()
        if view_radius < 1:
            raise ValueError(f"ViewMemory needs view_radius >= 1, got {view_radius}.")
        self.view_radius = view_radius
        self.register_buffer("_span", torch.arange(2 * view_radius + 1), False)

    def padded(self, height: int, width: int) -> tuple[int, int]:
        """The memory's map size for a ``height x width`` grid."""
        return height + 2 * self.view_radius, width + 2 * self.view_radius

    def update(
        self,
        memory: Tensor,
        fresh: Tensor,
        positions: Tensor,
        walls: Tensor,
        agents: Tensor,
        landmarks: Tensor,
    ) -> Tensor:
        """``memory`` ``[M, H + 2k, W + 2k]`` uint8 with the agents ``fresh`` ``[M]`` (bool:
        their episode starts) forgotten and the views (``walls``, ``agents``, free own
        ``landmarks``: ``[M, S*S]`` bool) seen from ``positions`` ``[M, 2]`` (row, col)
        written in; a new tensor (``memory`` is left as it is)."""
        m, side, k = positions.shape[0], 2 * self.view_radius + 1, self.view_radius
        memory = torch.where(fresh.view(m, 1, 1), 0, memory).to(torch.uint8)
        rows = (positions[:, 0].view(m, 1, 1) + self._span.view(1, side, 1)).expand(m, side, side)
        cols = (positions[:, 1].view(m, 1, 1) + self._span.view(1, 1, side)).expand(m, side, side)
        index = torch.arange(m, device=positions.device).view(m, 1, 1).expand(m, side, side)
        blocked = (walls | agents).view(m, side, side).clone()
        blocked[:, k, k] = False  # the agent itself
        marks = (landmarks & ~agents).view(m, side, side)
        memory[index, rows, cols] = (SEEN | blocked * BLOCKED | marks * LANDMARK).to(torch.uint8)
        return memory

    def steps(self, memory: Tensor, positions: Tensor, open_step: Tensor) -> Tensor:
        """First moves ``[m]`` (1-4; 0 where no remembered path leads to a goal) of ``m``
        agents with memories ``memory`` ``[m, H + 2k, W + 2k]``, at ``positions`` ``[m, 2]``,
        whose moves ``open_step`` ``[m, 4]`` (up, down, left, right) are open now.

        The search of an agent stops as soon as it reaches the agent (or stops growing), and
        the agents still searching are packed together, so one long path does not keep the
        others' searches running."""
        m, device = memory.shape[0], memory.device
        if m == 0:
            return positions.new_zeros(0)
        k = self.view_radius
        height, width = memory.shape[-2:]
        inside = torch.zeros(height, width, dtype=torch.bool, device=device)
        inside[k : height - k, k : width - k] = True
        seen, was_blocked, marks = ((memory & bit).ne(0) for bit in (SEEN, BLOCKED, LANDMARK))
        passable = (inside & ~(seen & was_blocked)).view(m, -1)
        reached = (inside & (~seen | marks)).view(m, -1) & passable
        own = ((positions[:, 0] + k) * width + positions[:, 1] + k).unsqueeze(1)
        offsets = torch.tensor([-width, width, -1, 1], device=device)
        around = own + offsets.view(1, 4)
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
    ) -> None:
        super().__init__()
        self.policy, self.group = policy, group
        self.rules = GreedyFormationPolicy(
            group=group,
            view_radius=view_radius,
            n_teams=n_teams,
            turn_probability=turn_probability,
            reachable_only=reachable_only,
        )
        in_keys = [*policy.in_keys, (group, "observation"), (group, "last_action")]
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
        explore = self._exploring_moves(tensordict, flat_obs, empty, explore)
        action = tensordict.get((self.group, "action"))
        shape = action.shape
        action = torch.where(empty, explore, action.reshape(-1)).reshape(shape)
        tensordict.set((self.group, "action"), action)
        return tensordict

    def _exploring_moves(
        self, tensordict: TensorDictBase, flat_obs: Tensor, empty: Tensor, explore: Tensor
    ) -> Tensor:
        """The moves ``[M]`` of the agents marked ``empty``: the exploring walk ``explore``."""
        return explore


class MemorySearch(EmptyViewExplorer):
    """:class:`EmptyViewExplorer` whose exploring agents first walk a path through their memory
    of the episode (``assist=search``, with ``reachable_only``).

    An agent that sees no reachable free own landmark follows a shortest path through what it
    remembers (:class:`ViewMemory`) to the nearest remembered free landmark or never-seen
    cell, and takes the exploring move only where none is left.

    The memory lives in the tensordict, as a recurrent module's state does in torchrl: it reads
    ``(group, "assist_memory")`` (uint8 ``[*B, n, H + 2k, W + 2k]``, :data:`MEMORY_KEY`) and
    the root ``is_init`` (episode starts, from :class:`~torchrl.envs.InitTracker`), and writes
    ``("next", group, "assist_memory")``, which the env's step carries to the next step. A
    torchrl collector adds both keys to the env itself from :meth:`make_tensordict_primer`
    (``auto_register_policy_transforms``, :func:`phalanx.collectors.make_collector`); in a
    loop of ``env.step`` and :func:`~torchrl.envs.utils.step_mdp` without them, a missing
    memory counts as an episode start and a missing ``is_init`` as none. It also reads the
    agents' ``(group, "position")`` and the grid's size from the root ``grid_height`` and
    ``grid_width``.

    Args:
        n_agents: agents in ``group``, and ``grid``: (height, width) of the env: the shape of
            the memory that :meth:`make_tensordict_primer` declares.
    """

    def __init__(
        self,
        policy: TensorDictModuleBase,
        *,
        group: str,
        view_radius: int,
        n_agents: int,
        grid: tuple[int, int],
        n_teams: int = 1,
        turn_probability: float = 0.05,
    ) -> None:
        super().__init__(
            policy,
            group=group,
            view_radius=view_radius,
            n_teams=n_teams,
            turn_probability=turn_probability,
            reachable_only=True,
        )
        self.memory = ViewMemory(view_radius=view_radius)
        self.n_agents, self.grid = int(n_agents), (int(grid[0]), int(grid[1]))
        self.in_keys = list(
            dict.fromkeys(
                [*self.in_keys, (group, MEMORY_KEY), "is_init", (group, "position"), *GRID_KEYS]
            )
        )
        self.out_keys = [*self.out_keys, ("next", group, MEMORY_KEY)]

    def make_tensordict_primer(self) -> TensorDictPrimer:
        """The :class:`~torchrl.envs.TensorDictPrimer` declaring the memory (zeros at reset)."""
        memory = Unbounded(
            shape=(self.n_agents, *self.memory.padded(*self.grid)), dtype=torch.uint8
        )
        spec = Composite({self.group: Composite({MEMORY_KEY: memory}, shape=(self.n_agents,))})
        return TensorDictPrimer(spec, default_value=0, expand_specs=True, reset_key="_reset")

    def _exploring_moves(
        self, tensordict: TensorDictBase, flat_obs: Tensor, empty: Tensor, explore: Tensor
    ) -> Tensor:
        """``explore`` ``[M]`` with the memory's planned moves where a remembered path leads to
        a goal, after writing the current views into the memory."""
        positions = tensordict.get((self.group, "position"))
        group_shape = positions.shape[:-1]
        memory = tensordict.get((self.group, MEMORY_KEY), None)
        if memory is None:
            grid = (
                int(tensordict.get("grid_height").reshape(-1)[0]),
                int(tensordict.get("grid_width").reshape(-1)[0]),
            )
            memory = positions.new_zeros(
                (*group_shape, *self.memory.padded(*grid)), dtype=torch.uint8
            )
            fresh = torch.ones(group_shape, dtype=torch.bool, device=positions.device)
        else:
            is_init = tensordict.get("is_init", None)
            if is_init is None:
                fresh = torch.zeros(group_shape, dtype=torch.bool, device=positions.device)
            else:
                fresh = is_init.reshape(*tensordict.batch_size, 1).expand(group_shape)
        map_shape = memory.shape[-2:]
        positions = positions.reshape(-1, 2)
        walls, agents, landmarks = self.rules.planes(flat_obs)
        memory = self.memory.update(
            memory.reshape(-1, *map_shape), fresh.reshape(-1), positions, walls, agents, landmarks
        )
        tensordict.set(("next", self.group, MEMORY_KEY), memory.view(*group_shape, *map_shape))
        planners = empty.nonzero().squeeze(1)
        open_step = self.rules.open_moves(walls[planners], agents[planners])
        planned = self.memory.steps(memory[planners], positions[planners], open_step)
        planned_all = torch.zeros_like(explore)
        planned_all[planners] = planned
        return torch.where(planned_all.ne(0), planned_all, explore)
