"""Landmark patterns for :class:`~phalanx.envs.formation.FormationEnv`.

A pattern is a bool mask ``[H, W]`` (True = landmark). Sources:

- :func:`random_landmarks`: domain randomization (thesis section 5.4.3). Every call draws a new
  pattern per sub-env, mixing filled blobs (rotated ellipses), strokes (two-segment polylines,
  1 to 4 cells wide) and scattered single cells, with **exactly** ``count`` landmarks. The
  components are drawn as a score field (1 at a component's core, falling off with the
  distance to it) and the ``count`` best cells are kept, so the count is met by growing or
  thinning every component a little instead of cutting one off. Vectorized over sub-envs.
- :func:`named_shape`: the thesis's test shapes "x", "o", "house", "dolphin", "mandala",
  drawn procedurally as outlines at any grid size (strokes ``max(1, round(min(H, W) / 60))``
  cells wide: 2 cells on 150x150), sized so that on 150x150 they hold the thesis's landmark
  counts (X 532, dolphin 853, mandala 1,636); "x_full" ... "mandala_full" fill the grid.
- :func:`load_shape`: a name, a text file (``#`` = landmark, any other character empty),
  a PNG (dark pixel, luminance < 128 after compositing on white, = landmark; one pixel one
  cell) or a bool tensor ``[h, w]``. Files and tensors keep their size and are centred on the
  grid; anything that does not fit, or holds no landmark, is a ``ValueError``.
- :func:`spiral` and :func:`letter`: thin and thick test patterns for zero-shot evaluation,
  also by name (:data:`ZERO_SHOT_NAMES`): "spiral" (1-cell lines, 1.75 turns: 115 landmarks on
  40x40), "spiral2" (2-cell lines, one turn: 146 on 40x40) and "letter_a" ... "letter_z" (block
  letters of 3-cell strokes: the 5x7 glyph scaled 3x, e.g. "letter_f" 126 landmarks, "letter_t"
  99). Any name takes a stroke suffix ``"<name>:<stroke>"`` ("x:1", "spiral:2", "letter_e:4").
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import torch
from PIL import Image, ImageDraw, UnidentifiedImageError
from torch import Tensor

#: names accepted by :func:`named_shape`.
SHAPE_NAMES = ("x", "o", "house", "dolphin", "mandala")
#: zero-shot test shapes accepted by :func:`named_shape` besides :data:`SHAPE_NAMES`.
ZERO_SHOT_NAMES = ("spiral", "spiral2", *(f"letter_{char.lower()}" for char in "AEFHLTUZ"))
#: file suffixes accepted by :func:`load_shape`.
SHAPE_SUFFIXES = (".txt", ".png")

# Dolphin silhouette facing right on a 100-unit canvas, (x, y) with y down: beak, melon,
# falcate dorsal fin, flukes, belly and pectoral fin; drawn with a slight arch (leaping).
_DOLPHIN = (
    (99, 35), (90, 33.5), (86, 32.5), (84, 28), (80, 23), (74, 20), (62, 17), (54, 17), (50, 12),
    (45, 6), (40, 3), (41, 8), (42, 13), (40, 19), (34, 21), (24, 27), (16, 32), (11, 34), (7, 29),
    (3, 24), (4, 30), (7, 36), (3, 44), (5, 45), (11, 39), (18, 39), (28, 41), (40, 42), (56, 42),
    (48, 51), (51, 52), (63, 41), (72, 40), (80, 39), (85, 37.5), (90, 36.5),
)  # fmt: skip
_DOLPHIN_EYE = (83, 30)
_DOLPHIN_ARCH = 0.006

# 5x7 glyphs for :func:`letter` (thick block letters).
_GLYPHS = {
    "A": (".###.", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"),
    "E": ("#####", "#....", "#....", "####.", "#....", "#....", "#####"),
    "F": ("#####", "#....", "#....", "####.", "#....", "#....", "#...."),
    "H": ("#...#", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"),
    "L": ("#....", "#....", "#....", "#....", "#....", "#....", "#####"),
    "T": ("#####", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."),
    "U": ("#...#", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."),
    "Z": ("#####", "....#", "...#.", "..#..", ".#...", "#....", "#####"),
}


def stroke_width(height: int, width: int) -> int:
    """Outline width in cells of the named shapes on an ``height x width`` grid."""
    return max(1, round(min(height, width) / 60))


def _check_size(height: int, width: int) -> None:
    for name, value in (("height", height), ("width", width)):
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise ValueError(f"{name} must be a positive integer, got {value!r}.")


def _canvas(height: int, width: int) -> tuple[Image.Image, ImageDraw.ImageDraw]:
    image = Image.new("1", (width, height), 0)
    return image, ImageDraw.Draw(image)


def _to_mask(image: Image.Image) -> Tensor:
    return torch.from_numpy(np.array(image, dtype=bool))


def _box(height: int, width: int, margin: float = 0.08) -> tuple[float, float, float, float]:
    """Centered square drawing box ``(left, top, side_x, side_y)`` in pixel units."""
    side = min(height, width) * (1 - 2 * margin)
    return (width - side) / 2, (height - side) / 2, side, side


def _outline(filled: Tensor, stroke: int) -> Tensor:
    """Cells of ``filled`` within ``stroke`` cells (chessboard distance) of its outside."""
    outside = (~filled).float()[None, None]
    padded = torch.nn.functional.pad(outside, (stroke,) * 4, value=1.0)
    near = torch.nn.functional.max_pool2d(padded, 2 * stroke + 1, stride=1)[0, 0] > 0
    return filled & near


def _unit_grid(height: int, width: int, margin: float) -> tuple[Tensor, Tensor, float]:
    """Cell centres in box units ``(u [1, W], v [H, 1], half)``: u right, v down, the centred
    square drawing box spans [-1, 1] and ``half`` cells is one unit. Shapes drawn in these
    units are exactly as symmetric as their geometry, on any grid size."""
    half = max((min(height, width) * (1 - 2 * margin) - 1) / 2, 0.5)
    u = (torch.arange(width, dtype=torch.float64) - (width - 1) / 2).view(1, -1) / half
    v = (torch.arange(height, dtype=torch.float64) - (height - 1) / 2).view(-1, 1) / half
    return u, v, half


def _polylines_distance(u: Tensor, v: Tensor, polylines: list[list[tuple[float, float]]]) -> Tensor:
    """``[H, W]`` distance (box units) from every cell centre to the nearest polyline."""
    starts = torch.tensor([p for line in polylines for p in line[:-1]], dtype=torch.float64)
    ends = torch.tensor([p for line in polylines for p in line[1:]], dtype=torch.float64)
    u0, v0 = starts[:, :1, None], starts[:, 1:, None]
    du, dv = ends[:, :1, None] - u0, ends[:, 1:, None] - v0
    along = (((u - u0) * du + (v - v0) * dv) / (du**2 + dv**2).clamp_min(1e-12)).clamp(0, 1)
    return ((u - u0 - along * du) ** 2 + (v - v0 - along * dv) ** 2).sqrt().amin(0)


def _circle_distance(u: Tensor, v: Tensor, centre: tuple[float, float], radius: float) -> Tensor:
    """``[H, W]`` distance (box units) from every cell centre to a circle."""
    return (((u - centre[0]) ** 2 + (v - centre[1]) ** 2).sqrt() - radius).abs()


def _within(distance: Tensor, half: float, stroke: float) -> Tensor:
    """Cells whose centre lies within half a stroke (cells) of a line (ties included)."""
    return distance * half <= stroke / 2 + 1e-6


def _rectangle(left: float, top: float, right: float, bottom: float) -> list[tuple[float, float]]:
    return [(left, top), (right, top), (right, bottom), (left, bottom), (left, top)]


def _draw_x(height: int, width: int, stroke: int) -> Tensor:
    u, v, half = _unit_grid(height, width, 0.08)
    diagonals = [[(-1.0, -1.0), (1.0, 1.0)], [(-1.0, 1.0), (1.0, -1.0)]]
    return _within(_polylines_distance(u, v, diagonals), half, stroke)


def _draw_o(height: int, width: int, stroke: int) -> Tensor:
    u, v, half = _unit_grid(height, width, 0.08)
    return _within(_circle_distance(u, v, (0.0, 0.0), 1.0), half, stroke)


def _draw_house(height: int, width: int, stroke: int) -> Tensor:
    u, v, half = _unit_grid(height, width, 0.08)
    eaves = -0.16
    lines = [
        [(-1.0, eaves), (0.0, -1.0), (1.0, eaves), (-1.0, eaves)],
        [(-0.76, eaves), (-0.76, 1.0), (0.76, 1.0), (0.76, eaves)],
        [(-0.16, 1.0), (-0.16, 0.4), (0.16, 0.4), (0.16, 1.0)],
        _rectangle(-0.52, 0.1, -0.28, 0.34),
        _rectangle(0.28, 0.1, 0.52, 0.34),
    ]
    return _within(_polylines_distance(u, v, lines), half, stroke)


def _fit_points(points: np.ndarray, height: int, width: int, margin: float) -> np.ndarray:
    """Scale ``[m, 2]`` (x, y) points into the centred drawing box, keeping their aspect."""
    left, top, side_x, side_y = _box(height, width, margin)
    low, high = points.min(0), points.max(0)
    scale = min((side_x - 1) / (high[0] - low[0]), (side_y - 1) / (high[1] - low[1]))
    offset = np.array([left, top]) + (np.array([side_x, side_y]) - 1 - scale * (high - low)) / 2
    return (points - low) * scale + offset


def _draw_dolphin(height: int, width: int, stroke: int) -> Tensor:
    raw = np.array((*_DOLPHIN, _DOLPHIN_EYE), dtype=np.float64)
    raw[:, 1] += _DOLPHIN_ARCH * (raw[:, 0] - 50) ** 2
    points = _fit_points(raw, height, width, margin=0.04)
    image, draw = _canvas(height, width)
    draw.polygon([tuple(point) for point in points[:-1]], fill=1)
    filled = _to_mask(image)
    eye_image, eye_draw = _canvas(height, width)
    (eye_x, eye_y), radius = points[-1], max(0.5, stroke / 2)
    eye_draw.ellipse([eye_x - radius, eye_y - radius, eye_x + radius, eye_y + radius], fill=1)
    return _outline(filled, stroke) | (_to_mask(eye_image) & filled)


def _draw_mandala(height: int, width: int, stroke: int) -> Tensor:
    u, v, half = _unit_grid(height, width, 0.04)
    mask = torch.zeros(height, width, dtype=torch.bool)
    for radius in (1.0, 0.62, 0.2):
        mask |= _within(_circle_distance(u, v, (0.0, 0.0), radius), half, stroke)
    petals = 8
    dot_radius = max(0.07, 0.5 / half)
    for index in range(petals):
        angle = 2 * math.pi * index / petals
        petal = (0.41 * math.cos(angle), 0.41 * math.sin(angle))
        mask |= _within(_circle_distance(u, v, petal, 0.21), half, stroke)
        dot_angle = angle + math.pi / petals
        dot = (0.81 * math.cos(dot_angle), 0.81 * math.sin(dot_angle))
        mask |= _circle_distance(u, v, dot, 0.0) <= dot_radius + 1e-6
    return mask


_DRAWERS = {
    "x": _draw_x,
    "o": _draw_o,
    "house": _draw_house,
    "dolphin": _draw_dolphin,
    "mandala": _draw_mandala,
}
#: the old drawings that fill the grid (what runs before the thesis sizes were evaluated on).
FULL_NAMES = tuple(f"{name}_full" for name in SHAPE_NAMES)
#: side of the named shapes' drawing square over the grid's, chosen so that on the thesis's
#: 150x150 grid they hold its landmark counts: the X 532 (510-550 agents, figure 5.9), the
#: dolphin 853 (864) and the mandala 1,636 (1,669, section 5.5.4); the thesis gives no count
#: for the O and the house, drawn at the X's size (560 and 1,038).
THESIS_SIDE = {"x": 0.707, "o": 0.707, "house": 0.707, "dolphin": 0.893, "mandala": 0.587}


def _thesis_size(name: str, height: int, width: int, stroke: int) -> Tensor:
    """``name`` drawn in a centred square of :data:`THESIS_SIDE` of the grid (the stroke
    stays the full grid's), the margins kept even so the shape stays centred."""
    side = THESIS_SIDE[name]
    inner = [size - 2 * round(size * (1 - side) / 2) for size in (height, width)]
    return center_mask(_DRAWERS[name](*inner, stroke), height, width, source=name)


def _zero_shot(name: str, height: int, width: int, stroke: int | None) -> Tensor:
    if name.startswith("letter_"):
        return letter(name[len("letter_") :], height, width, stroke=3 if stroke is None else stroke)
    if name == "spiral2":
        return spiral(height, width, stroke=2 if stroke is None else stroke, turns=1.0)
    return spiral(height, width, stroke=1 if stroke is None else stroke, turns=1.75)


def split_stroke(name: str) -> tuple[str, int | None]:
    """``"<name>:<stroke>"`` -> ``(name, stroke)``; a plain name -> ``(name, None)``."""
    base, sep, suffix = name.partition(":")
    if not sep:
        return name, None
    if not suffix.isdigit() or int(suffix) < 1:
        raise ValueError(f"shape {name!r}: the stroke after ':' must be a positive integer.")
    return base, int(suffix)


def is_named(name: str) -> bool:
    """Whether ``name`` (with an optional ``:<stroke>``) is a named or zero-shot shape."""
    base = name.partition(":")[0]
    return base in _DRAWERS or base in FULL_NAMES or base in ZERO_SHOT_NAMES


def named_shape(name: str, height: int, width: int, stroke: int | None = None) -> Tensor:
    """A named shape rasterized to an ``height x width`` grid.

    Args:
        name: one of :data:`SHAPE_NAMES`, drawn at the thesis's size (:data:`THESIS_SIDE`:
            on 150x150 the X has 532 landmarks, the dolphin 853, the mandala 1,636): "x" (two
            thick diagonals), "o" (a ring), "house" (outline with roof, door and windows),
            "dolphin" (silhouette outline with an eye), "mandala" (rings, petals and dots); all
            but the dolphin are distance fields around cell centres, so they keep their mirror
            symmetries on every grid size. ``"<name>_full"`` (:data:`FULL_NAMES`) draws the same
            to fill the grid. Or one of :data:`ZERO_SHOT_NAMES` (see the module docstring). A
            suffix ``":<stroke>"`` sets the stroke (``"o:3"``).
        stroke: line width in cells (default :func:`stroke_width`; zero-shot shapes: their own).

    Returns:
        ``[height, width]`` bool mask (CPU).
    """
    _check_size(height, width)
    base, suffix = split_stroke(name) if isinstance(name, str) else (name, None)
    stroke = suffix if stroke is None else stroke
    if base in ZERO_SHOT_NAMES:
        return _zero_shot(base, height, width, stroke)
    stroke = stroke_width(height, width) if stroke is None else stroke
    if base in FULL_NAMES:
        return _DRAWERS[base.removesuffix("_full")](height, width, stroke)
    if base not in _DRAWERS:
        raise ValueError(
            f"unknown shape name {name!r}; expected one of "
            f"{', '.join((*SHAPE_NAMES, *FULL_NAMES, *ZERO_SHOT_NAMES))} (optionally ':<stroke>')."
        )
    return _thesis_size(base, height, width, stroke)


def spiral(height: int, width: int, stroke: int = 1, turns: float = 3.0) -> Tensor:
    """Archimedean spiral of ``stroke``-cell lines, centred (a thin zero-shot test shape).

    Returns:
        ``[height, width]`` bool mask.
    """
    _check_size(height, width)
    if stroke < 1:
        raise ValueError(f"stroke must be >= 1, got {stroke}.")
    image, draw = _canvas(height, width)
    left, top, side_x, side_y = _box(height, width, margin=0.04)
    centre_x, centre_y = left + (side_x - 1) / 2, top + (side_y - 1) / 2
    radius = (side_x - 1) / 2
    samples = max(64, int(40 * turns * math.sqrt(radius + 1)))
    angles = np.linspace(0.0, 2 * math.pi * turns, samples)
    radii = radius * angles / angles[-1]
    points = list(
        zip(centre_x + radii * np.cos(angles), centre_y + radii * np.sin(angles), strict=True)
    )
    draw.line(points, fill=1, width=stroke, joint="curve")
    return _to_mask(image)


def letter(char: str, height: int, width: int, stroke: int | None = None) -> Tensor:
    """Thick block letter (a 5x7 glyph scaled ``stroke`` times), centred.

    ``char`` is one of "AEFHLTUZ"; ``stroke`` (cells per glyph cell, the stroke width) defaults
    to the largest that fills 90 % of the grid. Returns a ``[height, width]`` bool mask.
    """
    _check_size(height, width)
    glyph = _GLYPHS.get(char.upper()) if isinstance(char, str) else None
    if glyph is None:
        raise ValueError(f"letter {char!r} has no glyph; expected one of {''.join(_GLYPHS)}.")
    cells = torch.tensor([[c == "#" for c in row] for row in glyph])
    if height < 7 or width < 5:
        raise ValueError(f"a letter needs a grid of at least 7x5 cells, got {height}x{width}.")
    if stroke is not None and (
        isinstance(stroke, bool) or not isinstance(stroke, int) or stroke < 1
    ):
        raise ValueError(f"stroke must be a positive integer, got {stroke!r}.")
    scale = max(1, min(int(height * 0.9) // 7, int(width * 0.9) // 5)) if stroke is None else stroke
    big = cells.repeat_interleave(scale, 0).repeat_interleave(scale, 1)
    return center_mask(big, height, width, source=f"letter {char!r}")


def center_mask(mask: Tensor, height: int, width: int, source: str = "shape") -> Tensor:
    """Place ``mask`` ``[h, w]`` at the centre of an empty ``[height, width]`` grid."""
    h, w = mask.shape
    if h > height or w > width:
        raise ValueError(f"{source} is {h}x{w} cells, larger than the {height}x{width} grid.")
    out = torch.zeros(height, width, dtype=torch.bool)
    top, left = (height - h) // 2, (width - w) // 2
    out[top : top + h, left : left + w] = mask.to(torch.bool).cpu()
    return out


def _read_text(path: Path) -> Tensor:
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(f"cannot read shape file {str(path)!r}: {error}") from None
    while lines and not lines[-1].strip():
        lines.pop()
    if not lines:
        raise ValueError(f"shape file {str(path)!r} is empty.")
    width = max(len(line) for line in lines)
    return torch.tensor([[c == "#" for c in line.ljust(width)] for line in lines])


def _read_png(path: Path) -> Tensor:
    try:
        with Image.open(path) as image:
            rgba = image.convert("RGBA")
    except (OSError, UnidentifiedImageError, ValueError) as error:
        raise ValueError(f"cannot read shape image {str(path)!r}: {error}") from None
    white = Image.new("RGBA", rgba.size, (255, 255, 255, 255))
    grey = Image.alpha_composite(white, rgba).convert("L")
    return torch.from_numpy(np.array(grey) < 128)


def load_shape(shape: str | os.PathLike | Tensor, height: int, width: int) -> Tensor:
    """Static landmark mask ``[height, width]`` bool from a name, a file or a tensor.

    Args:
        shape: a name of :data:`SHAPE_NAMES` or :data:`ZERO_SHOT_NAMES` (optionally
            ``"<name>:<stroke>"``), a path to a ``.txt`` (``#`` = landmark) or
            ``.png`` (dark = landmark) file, or a tensor ``[h, w]`` (bool or 0/1). Files and
            tensors keep their size and are centred.

    Raises:
        ValueError: unknown name, missing/unreadable/empty file, a pattern larger than the
            grid, or one without any landmark; the message names the value.
    """
    _check_size(height, width)
    if isinstance(shape, Tensor):
        if shape.dim() != 2:
            raise ValueError(f"a shape tensor must be [H, W], got shape {tuple(shape.shape)}.")
        mask, source = shape.detach().cpu() != 0, f"shape tensor {tuple(shape.shape)}"
    elif isinstance(shape, str) and is_named(shape):
        mask, source = named_shape(shape, height, width), f"shape {shape!r}"
    elif isinstance(shape, (str, os.PathLike)):
        path = Path(shape)
        if path.suffix.lower() not in SHAPE_SUFFIXES:
            raise ValueError(
                f"unknown shape {str(shape)!r}: expected 'random', one of "
                f"{', '.join((*SHAPE_NAMES, *ZERO_SHOT_NAMES))} (optionally ':<stroke>'), "
                "a .txt or .png file, or a bool tensor [H, W]."
            )
        if not path.is_file():
            raise ValueError(f"shape file {str(shape)!r} does not exist.")
        reader = _read_png if path.suffix.lower() == ".png" else _read_text
        mask, source = reader(path), f"shape file {str(shape)!r}"
    else:
        raise ValueError(f"unknown shape {shape!r}: expected a name, a file path or a tensor.")
    if not mask.any():
        raise ValueError(f"{source} contains no landmark.")
    return center_mask(mask, height, width, source=source)


def _active_slots(batch: int, slots: int, rand) -> Tensor:
    """``[b, K]`` bool: a random number (at least one) of the ``K`` component slots in use."""
    active = rand(batch, slots) < rand(batch, 1).clamp_min(1 / slots)
    active[:, 0] = True
    return active


def _blob_scores(
    rows: Tensor, cols: Tensor, scores: Tensor, budget: Tensor, rand, slots: int = 6
) -> None:
    """Raise ``scores`` ``[b, H, W]`` to ``1 - (d / r)^2`` of up to ``slots`` rotated ellipses.

    ``d / r`` is the ellipse's normalised distance, written as a quadratic form of the row
    and column offsets so that each slot costs a few broadcast passes over the grid.
    """
    batch, height, width = scores.shape
    active = _active_slots(batch, slots, rand)
    size = (0.5 + rand(batch, slots)) * active
    area = budget.view(-1, 1) * size**2 / (size**2).sum(1, keepdim=True)
    radius2 = (area / math.pi).clamp_min(0.25)
    centre_r, centre_c = rand(batch, slots) * height, rand(batch, slots) * width
    angle = rand(batch, slots) * math.pi
    stretch2 = 0.5 + 1.5 * rand(batch, slots)
    cos2, sin2, cross = angle.cos() ** 2, angle.sin() ** 2, angle.cos() * angle.sin()
    coef_rr = (cos2 / stretch2 + sin2 * stretch2) / radius2
    coef_cc = (sin2 / stretch2 + cos2 * stretch2) / radius2
    coef_rc = 2 * cross * (1 / stretch2 - stretch2) / radius2
    for slot in range(slots):
        d_r = rows - centre_r[:, slot].view(-1, 1, 1)
        d_c = cols - centre_c[:, slot].view(-1, 1, 1)
        form = coef_rr[:, slot].view(-1, 1, 1) * d_r**2 + coef_cc[:, slot].view(-1, 1, 1) * d_c**2
        form += (coef_rc[:, slot].view(-1, 1, 1) * d_r) * d_c
        form = torch.where(active[:, slot].view(-1, 1, 1), 1 - form, -math.inf)
        torch.maximum(scores, form, out=scores)


def _stroke_scores(
    rows: Tensor, cols: Tensor, scores: Tensor, budget: Tensor, rand, slots: int = 6
) -> None:
    """Raise ``scores`` ``[b, H, W]`` to ``1 - (d / w)^2`` of up to ``slots`` strokes.

    A stroke is a two-segment polyline of half-width ``w`` in {0.75, 1.25, 1.75, 2.25} cells
    (1 to 4 cells wide); ``d`` is the distance to the nearer segment.
    """
    batch, height, width = scores.shape
    active = _active_slots(batch, slots, rand)
    half_width = 0.75 + (rand(batch, slots) * 4).floor() * 0.5
    weight = (0.5 + rand(batch, slots)) * active
    area = budget.view(-1, 1) * weight / weight.sum(1, keepdim=True)
    length = (area / (2 * half_width)).clamp(1.0, 1.5 * (height + width))
    start_r, start_c = rand(batch, slots) * height, rand(batch, slots) * width
    angle = rand(batch, slots) * 2 * math.pi
    bend = angle + (rand(batch, slots) - 0.5) * 2.5
    mid_r, mid_c = start_r + 0.5 * length * angle.sin(), start_c + 0.5 * length * angle.cos()
    end_r, end_c = mid_r + 0.5 * length * bend.sin(), mid_c + 0.5 * length * bend.cos()
    for slot in range(slots):
        ends = [t[:, slot].view(-1, 1, 1) for t in (start_r, start_c, mid_r, mid_c, end_r, end_c)]
        distance2 = torch.minimum(
            _segment_distance2(rows, cols, *ends[:4]), _segment_distance2(rows, cols, *ends[2:])
        )
        inside = 1 - distance2 / half_width[:, slot].view(-1, 1, 1) ** 2
        inside = torch.where(active[:, slot].view(-1, 1, 1), inside, -math.inf)
        torch.maximum(scores, inside, out=scores)


def _segment_distance2(
    rows: Tensor, cols: Tensor, r0: Tensor, c0: Tensor, r1: Tensor, c1: Tensor
) -> Tensor:
    """``[b, H, W]`` squared distance of every cell centre to one segment (ends ``[b, 1, 1]``)."""
    seg_r, seg_c = r1 - r0, c1 - c0
    length2 = (seg_r**2 + seg_c**2).clamp_min(1e-6)
    d_r, d_c = rows - r0, cols - c0
    along = ((d_r * (seg_r / length2)) + d_c * (seg_c / length2)).clamp_(0, 1)
    return (d_r - along * seg_r) ** 2 + (d_c - along * seg_c) ** 2


def random_landmarks(
    num: int,
    height: int,
    width: int,
    count: int,
    *,
    blocked: Tensor | None = None,
    generator: torch.Generator | None = None,
    device: torch.device | str = "cpu",
) -> Tensor:
    """``num`` fresh random patterns with exactly ``count`` landmarks each.

    Each pattern spends a random share of ``count`` on scattered single cells (0-25 %), and
    splits the rest at random between up to 6 blobs and up to 6 strokes.

    Args:
        blocked: ``[num, H*W]`` or ``[H*W]`` bool cells that may not hold a landmark (walls).
        generator: the caller's seeded RNG (every draw comes from it).

    Returns:
        ``[num, height, width]`` bool.
    """
    _check_size(height, width)
    cells = height * width
    device = torch.device(device)
    if num == 0:
        return torch.zeros(0, height, width, dtype=torch.bool, device=device)
    free = cells if blocked is None else int((~blocked.view(-1, cells)).sum(1).min())
    if not 1 <= count <= free:
        raise ValueError(f"a random shape needs 1 <= count <= {free} free cells, got {count}.")

    def rand(*size: int) -> Tensor:
        return torch.rand(size, generator=generator, device=device)

    rows = torch.arange(height, device=device, dtype=torch.float32).view(1, -1, 1)
    cols = torch.arange(width, device=device, dtype=torch.float32).view(1, 1, -1)
    point_share = 0.25 * rand(num)
    blob_share = (1 - point_share) * rand(num)
    stroke_share = 1 - point_share - blob_share
    # Overlaps eat area: aim the components ~15 % over their share and let top-k trim.
    scores = torch.full((num, height, width), -math.inf, device=device)
    _blob_scores(rows, cols, scores, 1.15 * count * blob_share, rand)
    _stroke_scores(rows, cols, scores, 1.15 * count * stroke_share, rand)
    scores = scores.view(num, cells)
    points = rand(num, cells) < (point_share * count / cells).view(-1, 1)
    scores = torch.where(points, 2.0, scores) + 1e-3 * rand(num, cells)
    if blocked is not None:
        scores = scores.masked_fill(blocked.view(-1, cells).expand(num, cells), -math.inf)
    chosen = scores.topk(count, dim=1).indices
    mask = torch.zeros(num, cells, dtype=torch.bool, device=device)
    return mask.scatter_(1, chosen, True).view(num, height, width)
