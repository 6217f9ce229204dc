"""RGB frames of grid worlds, animated GIFs and rollout recording.

:func:`draw_grid` paints one sub-environment as an ``[H*cell, W*cell, 3]`` uint8 image, fully
vectorized (cells are filled by block repetition, agents by fancy indexing, with no Python loop
over agents or pixels), so recording hundreds of frames of 800 agents stays cheap.

Legend:

- floor light grey, walls/obstacles dark grey;
- landmarks: the cell tinted with a pale shade of the owning team's colour;
- agents: a square in the team colour (team 0 red, 1 blue, 2 green, 3 orange, 4 purple, then
  5 more from the tab10 palette), inset by a pixel or more when cells are >= 4 px so that neighbours
  stay apart; ``hp`` fades the square toward white (full hp = full colour);
- committed agents: darker square with a white dot in the centre (the dot needs cells >= 5 px);
- facing (0 up, 1 right, 2 down, 3 left): a dark notch on the facing edge of the square;
- dead agents (``alive`` False) are not drawn.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np
import torch
from PIL import Image
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import EnvBase
from torchrl.envs.utils import step_mdp

#: RGB colour of each team index (red and blue first, for the battle's two teams).
TEAM_COLORS = np.array(
    [
        [214, 39, 40],
        [31, 119, 180],
        [44, 160, 44],
        [255, 127, 14],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [127, 127, 127],
        [188, 189, 34],
        [23, 190, 207],
    ],
    dtype=np.float64,
)
FLOOR_COLOR = np.array([240, 240, 240], dtype=np.float64)
WALL_COLOR = np.array([64, 64, 64], dtype=np.float64)
NOTCH_COLOR = np.array([20, 20, 20], dtype=np.float64)
DOT_COLOR = np.array([255, 255, 255], dtype=np.float64)
WHITE = np.array([255, 255, 255], dtype=np.float64)
#: share of the team colour in a landmark's tint (the rest is white).
LANDMARK_TINT = 0.3
#: brightness factor of a committed agent's square.
COMMITTED_SHADE = 0.6
#: largest auto cell size in pixels, and the width the auto size aims at.
MAX_AUTO_CELL = 40
TARGET_WIDTH = 600


def _as_numpy(value, name: str, dtype) -> np.ndarray:
    if isinstance(value, torch.Tensor):
        value = value.detach().cpu().numpy()
    try:
        return np.asarray(value, dtype=dtype)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be array-like of {np.dtype(dtype).name}: {error}") from None


def _per_agent(value, name: str, n: int, dtype, default) -> np.ndarray:
    if value is None:
        return np.full(n, default, dtype=dtype)
    array = _as_numpy(value, name, dtype).reshape(-1)
    if array.shape != (n,):
        raise ValueError(f"{name} must have one entry per agent ({n}), got shape {array.shape}.")
    return array


def auto_cell(height: int, width: int) -> int:
    """Cell size in pixels so the image is at most ~600 px on its long side, and >= 2 px."""
    return int(max(2, min(MAX_AUTO_CELL, TARGET_WIDTH // max(height, width, 1))))


def _cell_masks(cell: int) -> dict[str, np.ndarray]:
    """Bool ``[cell, cell]`` masks inside one cell: body, centre dot and the 4 facing notches."""
    gap = max(1, cell // 10) if cell >= 4 else 0
    lo, hi = gap, cell - gap
    body = np.zeros((cell, cell), dtype=bool)
    body[lo:hi, lo:hi] = True
    dot = np.zeros((cell, cell), dtype=bool)
    if cell >= 5:
        size = max(1, cell // 4)
        start = (cell - size) // 2
        dot[start : start + size, start : start + size] = True
    depth = max(1, (hi - lo) // 4)
    span = max(1, (hi - lo) // 3)
    mid = lo + (hi - lo - span) // 2
    notches = np.zeros((4, cell, cell), dtype=bool)
    notches[0, lo : lo + depth, mid : mid + span] = True
    notches[1, mid : mid + span, hi - depth : hi] = True
    notches[2, hi - depth : hi, mid : mid + span] = True
    notches[3, mid : mid + span, lo : lo + depth] = True
    return {"body": body, "dot": dot, "notches": notches}


def _to_uint8(colors: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(colors), 0, 255).astype(np.uint8)


def _paint(
    image: np.ndarray, cell: int, positions: np.ndarray, mask: np.ndarray, colors: np.ndarray
) -> None:
    """Paint ``mask`` (one cell's pixels) at every position; ``colors`` ``[n, 3]`` or ``[3]``."""
    if positions.shape[0] == 0 or not mask.any():
        return
    d_row, d_col = np.nonzero(mask)
    rows = positions[:, :1] * cell + d_row[None, :]
    cols = positions[:, 1:] * cell + d_col[None, :]
    colors = np.broadcast_to(_to_uint8(colors), (positions.shape[0], 3))
    image[rows, cols] = colors[:, None, :]


def _background(walls: np.ndarray, landmarks: Sequence[np.ndarray], n_colors: int) -> np.ndarray:
    height, width = walls.shape
    cells = np.broadcast_to(FLOOR_COLOR, (height, width, 3)).copy()
    if len(landmarks) > n_colors:
        raise ValueError(f"at most {n_colors} landmark maps (teams), got {len(landmarks)}.")
    for team, landmark in enumerate(landmarks):
        mask = _as_numpy(landmark, f"landmarks[{team}]", bool)
        if mask.shape != walls.shape:
            raise ValueError(
                f"landmarks[{team}] must have the walls' shape {walls.shape}, got {mask.shape}."
            )
        cells[mask] = WHITE + LANDMARK_TINT * (TEAM_COLORS[team] - WHITE)
    cells[walls] = WALL_COLOR
    return cells


def draw_grid(
    *,
    walls,
    landmarks: Sequence,
    positions,
    teams,
    committed=None,
    alive=None,
    facing=None,
    hp=None,
    cell: int | None = None,
) -> np.ndarray:
    """Paint one grid world; numpy arrays or CPU/GPU tensors are accepted.

    Args:
        walls: ``[H, W]`` bool, walls and obstacles.
        landmarks: one ``[H, W]`` bool map per team (may be empty).
        positions: ``[n, 2]`` int (row, col) of every agent.
        teams: ``[n]`` int team index of every agent (0..9; 0 red, 1 blue).
        committed: ``[n]`` bool, agents frozen on a landmark (drawn darker with a white dot).
        alive: ``[n]`` bool; dead agents are not drawn (default: all alive).
        facing: ``[n]`` int 0 up, 1 right, 2 down, 3 left (a notch on that edge).
        hp: ``[n]`` float in ``[0, 1]``; lower hp fades the agent's colour toward white.
        cell: pixels per cell; ``None`` picks :func:`auto_cell` (image <= ~600 px, >= 2 px/cell).

    Returns:
        ``[H*cell, W*cell, 3]`` uint8 RGB image.
    """
    walls = _as_numpy(walls, "walls", bool)
    if walls.ndim != 2 or 0 in walls.shape:
        raise ValueError(f"walls must be a non-empty [H, W] bool map, got shape {walls.shape}.")
    height, width = walls.shape
    if cell is None:
        cell = auto_cell(height, width)
    if not isinstance(cell, (int, np.integer)) or isinstance(cell, bool) or cell < 1:
        raise ValueError(f"cell must be a positive integer number of pixels, got {cell!r}.")
    positions = _as_numpy(positions, "positions", np.int64).reshape(-1, 2)
    n = positions.shape[0]
    teams = _per_agent(teams, "teams", n, np.int64, 0)
    alive = _per_agent(alive, "alive", n, bool, True)
    committed = _per_agent(committed, "committed", n, bool, False)
    hp = np.clip(_per_agent(hp, "hp", n, np.float64, 1.0), 0.0, 1.0)
    if n and (teams.min() < 0 or teams.max() >= len(TEAM_COLORS)):
        bad = teams[(teams < 0) | (teams >= len(TEAM_COLORS))][0]
        raise ValueError(f"team index {bad} is outside the palette 0..{len(TEAM_COLORS) - 1}.")
    shown = alive.copy()
    if n:
        inside = (positions[:, 0] >= 0) & (positions[:, 0] < height)
        inside &= (positions[:, 1] >= 0) & (positions[:, 1] < width)
        if not inside[shown].all():
            bad = positions[shown & ~inside][0].tolist()
            raise ValueError(f"agent position {bad} lies outside the {height}x{width} grid.")

    cells = _background(walls, landmarks, len(TEAM_COLORS))
    image = np.repeat(np.repeat(_to_uint8(cells), cell, axis=0), cell, axis=1)
    masks = _cell_masks(cell)
    pos = positions[shown]
    strength = (0.35 + 0.65 * hp[shown])[:, None]
    colors = WHITE + strength * (TEAM_COLORS[teams[shown]] - WHITE)
    frozen = committed[shown]
    colors[frozen] *= COMMITTED_SHADE
    _paint(image, cell, pos, masks["body"], colors)
    _paint(image, cell, pos[frozen], masks["dot"], DOT_COLOR)
    if facing is not None:
        facing = _per_agent(facing, "facing", n, np.int64, 0)[shown]
        if facing.size and (facing.min() < 0 or facing.max() > 3):
            raise ValueError(f"facing must be 0..3 (up, right, down, left), got {facing.max()}.")
        for direction in range(4):
            _paint(image, cell, pos[facing == direction], masks["notches"][direction], NOTCH_COLOR)
    return image


def save_gif(frames: Sequence[np.ndarray], path: str | os.PathLike, fps: float = 8) -> None:
    """Write ``frames`` (each ``[H, W, 3]`` uint8) as an animated GIF that loops forever.

    Each frame gets its own adaptive palette (exact for these few-colour frames, no dithering).
    Pillow merges consecutive identical frames into one longer frame.
    """
    if len(frames) == 0:
        raise ValueError("save_gif needs at least one frame, got none.")
    if fps <= 0:
        raise ValueError(f"fps must be positive, got {fps}.")
    shape = np.asarray(frames[0]).shape
    images = []
    for index, frame in enumerate(frames):
        frame = np.asarray(frame)
        if frame.shape != shape or frame.ndim != 3 or frame.shape[2] != 3:
            raise ValueError(
                f"frame {index} must be [H, W, 3] like frame 0 {shape}, got {frame.shape}."
            )
        image = Image.fromarray(frame.astype(np.uint8), mode="RGB")
        images.append(image.quantize(colors=256, dither=Image.Dither.NONE))
    images[0].save(
        path,
        save_all=True,
        append_images=images[1:],
        duration=max(1, round(1000 / fps)),
        loop=0,
        optimize=True,
    )


@torch.no_grad()
def record_rollout(
    env: EnvBase, policy: TensorDictModuleBase | None, steps: int, env_index: int = 0
) -> list[np.ndarray]:
    """Frames of one episode of sub-env ``env_index``: the reset frame, then one per step.

    Every step first draws random actions for all groups, then lets ``policy`` (if any)
    overwrite the actions it writes, so a policy for one team plays against random opponents.
    Stops after ``steps`` steps or when sub-env ``env_index`` is done; other sub-envs that end
    earlier are reset. Set the exploration type around the call for a greedy policy.

    Returns:
        ``steps + 1`` frames at most, each from ``env.render(env_index)``.
    """
    if steps < 0:
        raise ValueError(f"steps must be >= 0, got {steps}.")
    if not 0 <= env_index < max(1, env.batch_size.numel()):
        raise ValueError(f"env_index {env_index} is outside the env's batch {env.batch_size}.")
    tensordict = env.reset()
    frames = [env.render(env_index)]
    for _ in range(steps):
        tensordict = env.rand_action(tensordict)
        if policy is not None:
            tensordict = policy(tensordict)
        tensordict = env.step(tensordict)
        frames.append(env.render(env_index))
        if tensordict.get(("next", "done")).reshape(-1)[env_index]:
            break
        tensordict = env.maybe_reset(step_mdp(tensordict, keep_other=True))
    return frames
