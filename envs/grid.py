"""Grid kernels shared by every Phalanx environment.

Everything here works on whole batches at once: ``B`` sub-environments, ``n`` agents each,
on any device, with no Python loop over agents or environments. Cells are addressed by
``(row, col)`` int64 pairs; a flat index is ``row * width + col``.

- :func:`local_views` cuts every agent's ``(2k+1) x (2k+1)`` window (``k`` = ``view_radius``)
  out of ``C`` stacked planes in one gather, with everything outside the grid read as
  ``outside_value`` (1 on the wall channel, so the border looks like a wall).
- :func:`resolve_moves` applies simultaneous moves: a move into a wall, off the grid or into
  a cell occupied at the start of the step fails; when several agents aim at one free cell
  exactly one of them, drawn with the caller's generator, moves.
- :func:`occupancy` and :func:`scatter_planes` turn positions into ``[B, H*W]`` maps.
"""

from __future__ import annotations

import torch
from torch import Tensor

#: (d_row, d_col) of the five formation moves: stay, up, down, left, right.
MOVES_5 = torch.tensor([[0, 0], [-1, 0], [1, 0], [0, -1], [0, 1]], dtype=torch.int64)


def flat_index(pos: Tensor, width: int) -> Tensor:
    """``[..., 2]`` (row, col) -> ``[...]`` flat cell index ``row * width + col``."""
    return pos[..., 0] * width + pos[..., 1]


def occupancy(pos: Tensor, present: Tensor, height: int, width: int) -> Tensor:
    """Bool ``[B, H*W]``: True where an agent with ``present`` True (``[B, n]``) stands."""
    batch = pos.shape[0]
    occ = torch.zeros(batch, height * width, dtype=torch.bool, device=pos.device)
    idx = flat_index(pos, width).clamp(0, height * width - 1)
    # amax, not a plain scatter: an absent agent must not erase a present one in its cell.
    return occ.scatter_reduce_(1, idx, present, reduce="amax")


def scatter_planes(
    pos: Tensor, present: Tensor, plane_of_agent: Tensor, n_planes: int, height: int, width: int
) -> Tensor:
    """Bool ``[B, n_planes, H*W]``: agent ``i`` marks plane ``plane_of_agent[..., i]``.

    ``plane_of_agent`` is ``[n]`` or ``[B, n]`` int64 (for example the team index).
    """
    batch, n = present.shape
    cells = height * width
    planes = torch.zeros(batch, n_planes * cells, dtype=torch.bool, device=pos.device)
    if n == 0:
        return planes.view(batch, n_planes, cells)
    idx = plane_of_agent.expand(batch, n) * cells + flat_index(pos, width)
    planes.scatter_reduce_(1, idx, present, reduce="amax")
    return planes.view(batch, n_planes, cells)


def window_offsets(view_radius: int, device: torch.device | str) -> tuple[Tensor, Tensor]:
    """Row and column offsets ``[S, S]`` of a ``S = 2k+1`` window centred on an agent."""
    span = torch.arange(-view_radius, view_radius + 1, device=device)
    return span.view(-1, 1).expand(-1, span.numel()), span.view(1, -1).expand(span.numel(), -1)


def local_views(
    planes: Tensor, pos: Tensor, view_radius: int, outside_value: Tensor | None = None
) -> Tensor:
    """Every agent's local window of ``planes``.

    Args:
        planes: ``[B, C, H, W]`` (any dtype; uint8/bool planes stay small).
        pos: ``[B, n, 2]`` int64 (row, col) of each agent.
        view_radius: ``k``; the window is ``(2k+1) x (2k+1)``.
        outside_value: ``[C]`` value each channel reads outside the grid (default 0).

    Returns:
        ``[B, n, C, 2k+1, 2k+1]`` in the dtype of ``planes``.
    """
    batch, channels, height, width = planes.shape
    n = pos.shape[1]
    radius = view_radius
    padded = torch.nn.functional.pad(planes, (radius, radius, radius, radius))
    if outside_value is not None:
        border = torch.ones(height, width, dtype=torch.bool, device=planes.device)
        border = ~torch.nn.functional.pad(border, (radius, radius, radius, radius))
        fill = outside_value.to(planes.dtype).view(1, channels, 1, 1)
        padded = torch.where(border, fill, padded)
    padded_width = width + 2 * radius
    d_row, d_col = window_offsets(radius, planes.device)
    # pos is in unpadded coordinates; window cell (r, c) sits at pos + (r, c) + radius - radius.
    rows = pos[..., 0].view(batch, n, 1, 1) + d_row + radius
    cols = pos[..., 1].view(batch, n, 1, 1) + d_col + radius
    side = 2 * radius + 1
    idx = (rows * padded_width + cols).view(batch, 1, n * side * side)
    flat = padded.reshape(batch, channels, -1)
    views = flat.gather(2, idx.expand(batch, channels, -1))
    return views.view(batch, channels, n, side, side).transpose(1, 2)


def resolve_moves(
    pos: Tensor,
    delta: Tensor,
    movable: Tensor,
    blocked: Tensor,
    present: Tensor,
    height: int,
    width: int,
    generator: torch.Generator | None = None,
) -> tuple[Tensor, Tensor]:
    """Simultaneous moves with the Phalanx conflict rules.

    Args:
        pos: ``[B, n, 2]`` int64 positions at the start of the step.
        delta: ``[B, n, 2]`` int64 intended displacement (0, 0 for "stay").
        movable: ``[B, n]`` bool, agents allowed to move this step (alive, not committed).
        blocked: ``[B, H*W]`` bool static blockers (walls, obstacles).
        present: ``[B, n]`` bool, agents that occupy their cell at the start of the step.
        generator: RNG that picks the one winner of a contested cell.

    Returns:
        ``(new_pos, moved)``: ``[B, n, 2]`` positions and ``[B, n]`` bool, True where an
        agent changed cell.
    """
    batch, n = movable.shape
    cells = height * width
    target = pos + delta
    inside = (
        (target[..., 0] >= 0)
        & (target[..., 0] < height)
        & (target[..., 1] >= 0)
        & (target[..., 1] < width)
    )
    wants = movable & delta.ne(0).any(-1) & inside
    target_idx = flat_index(target, width).clamp(0, cells - 1)
    occupied = occupancy(pos, present, height, width) | blocked
    wants &= ~occupied.gather(1, target_idx)
    # Unique random priority per agent: a random integer with the agent index as tiebreak.
    draws = torch.randint(
        0, 1 << 40, (batch, n), generator=generator, device=pos.device, dtype=torch.int64
    )
    priority = torch.where(wants, draws * n + torch.arange(n, device=pos.device), -1)
    best = torch.full((batch, cells), -1, dtype=torch.int64, device=pos.device)
    best.scatter_reduce_(1, target_idx, priority, reduce="amax")
    moved = wants & best.gather(1, target_idx).eq(priority)
    new_pos = torch.where(moved.unsqueeze(-1), target, pos)
    return new_pos, moved


def random_free_cells(free: Tensor, count: int, generator: torch.Generator | None = None) -> Tensor:
    """Draw ``count`` distinct cells per env among ``free`` (``[B, H*W]`` bool).

    Returns ``[B, count]`` flat indices. Callers check beforehand that every env has at least
    ``count`` free cells (the environments raise a clear ``ValueError`` otherwise).
    """
    scores = torch.rand(free.shape, generator=generator, device=free.device)
    scores = torch.where(free, scores, -1.0)
    return scores.topk(count, dim=1).indices
