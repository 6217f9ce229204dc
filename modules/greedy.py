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

The same rules serve as an assist around any policy: :mod:`phalanx.modules.assist`.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import Tensor

#: (d_row, d_col) of the four moves 1 up, 2 down, 3 left, 4 right.
_STEPS = ((-1, 0), (1, 0), (0, -1), (0, 1))


def dilate(cells: Tensor) -> Tensor:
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
        grown = dilate(reached) & passable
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
