"""Landmark patterns: random domain randomization, named shapes, files, tensors, bad input."""

from __future__ import annotations

import pytest
import torch
from phalanx.envs.formation import FormationEnv
from phalanx.envs.shapes import (
    SHAPE_NAMES,
    ZERO_SHOT_NAMES,
    is_named,
    letter,
    load_shape,
    named_shape,
    random_landmarks,
    spiral,
)
from PIL import Image


def has_filled_block(mask: torch.Tensor, size: int = 3) -> bool:
    pooled = torch.nn.functional.avg_pool2d(mask.float()[None, None], size, stride=1)
    return bool((pooled == 1).any())


def isolated_cells(mask: torch.Tensor) -> int:
    padded = torch.nn.functional.pad(mask.float()[None, None], (1, 1, 1, 1))
    neighbours = torch.nn.functional.conv2d(padded, torch.ones(1, 1, 3, 3))[0, 0] - mask.float()
    return int((mask & (neighbours == 0)).sum())


@pytest.mark.parametrize("name", SHAPE_NAMES)
@pytest.mark.parametrize(("height", "width"), [(12, 12), (40, 40), (60, 90)])
def test_named_shapes_fit_any_grid(name, height, width):
    mask = named_shape(name, height, width)
    assert mask.shape == (height, width) and mask.dtype == torch.bool
    assert 0.01 * height * width < mask.sum() < 0.6 * height * width
    rows, cols = mask.nonzero().unbind(1)
    # centred: the bounding box's centre lies near the grid's centre
    assert abs((rows.min() + rows.max()) / 2 - (height - 1) / 2) <= 0.2 * height
    assert abs((cols.min() + cols.max()) / 2 - (width - 1) / 2) <= 0.2 * width


def test_named_shapes_scale_and_keep_their_symmetry():
    for name in SHAPE_NAMES:
        assert named_shape(name, 150, 150).sum() > 3 * named_shape(name, 40, 40).sum()
    x, o = named_shape("x", 41, 41), named_shape("o", 41, 41)
    assert torch.equal(x, x.flip(1)) and torch.equal(x, x.flip(0))
    assert torch.equal(o, o.flip(0)) and torch.equal(o, o.t())
    o_large = named_shape("o", 60, 60)
    assert not o_large[25:35, 25:35].any()  # a ring, hollow in the middle
    house = named_shape("house", 60, 60)
    assert torch.equal(house, house.flip(1))
    mandala = named_shape("mandala", 60, 60)
    assert torch.equal(mandala, mandala.flip(1)) and torch.equal(mandala, mandala.flip(0))


def test_named_shapes_hold_the_thesis_landmark_counts_on_150x150():
    """Figure 5.9's X has 510-550 agents, section 5.5.4's dolphin 864 and mandala 1,669 (one
    agent per landmark); the old drawings that fill the grid stay as ``<name>_full``."""
    counts = {name: int(named_shape(name, 150, 150).sum()) for name in SHAPE_NAMES}
    assert 510 <= counts["x"] <= 550
    assert abs(counts["dolphin"] - 864) <= 0.03 * 864
    assert abs(counts["mandala"] - 1669) <= 0.03 * 1669
    assert counts["o"] < counts["dolphin"] < counts["house"] < counts["mandala"]
    for name in SHAPE_NAMES:
        full = named_shape(f"{name}_full", 150, 150)
        assert full.sum() > counts[name] and is_named(f"{name}_full:3")
    assert int(named_shape("x_full", 150, 150).sum()) == 756


def test_random_landmarks_exact_count_blocked_and_seeded():
    blocked = torch.zeros(40 * 30, dtype=torch.bool)
    blocked[:300] = True
    draw = random_landmarks(
        4, 40, 30, 120, blocked=blocked, generator=torch.Generator().manual_seed(0)
    )
    assert draw.shape == (4, 40, 30)
    assert draw.view(4, -1).sum(1).tolist() == [120] * 4
    assert not draw.view(4, -1)[:, :300].any()
    assert not torch.equal(draw[0], draw[1])
    again = random_landmarks(
        4, 40, 30, 120, blocked=blocked, generator=torch.Generator().manual_seed(0)
    )
    assert torch.equal(draw, again)


def test_random_landmarks_mix_blobs_strokes_and_points():
    draw = random_landmarks(12, 60, 60, 160, generator=torch.Generator().manual_seed(1))
    with_blocks = sum(has_filled_block(mask) for mask in draw)
    with_points = sum(isolated_cells(mask) > 0 for mask in draw)
    assert with_blocks >= 8  # blobs or thick strokes in most patterns
    assert with_points >= 6  # scattered single cells in many
    assert all(isolated_cells(mask) < 0.5 * 160 for mask in draw)


def test_random_landmarks_bad_count():
    with pytest.raises(ValueError, match="26"):
        random_landmarks(1, 5, 5, 26)


def test_text_file_is_centred(tmp_path):
    path = tmp_path / "shape.txt"
    path.write_text("#.#\n.#\n")
    mask = load_shape(path, 5, 7)
    expected = torch.zeros(5, 7, dtype=torch.bool)
    expected[1, 2] = expected[1, 4] = expected[2, 3] = True
    assert torch.equal(mask, expected)


def test_png_dark_pixels_are_landmarks(tmp_path):
    image = Image.new("RGBA", (4, 2), (255, 255, 255, 255))
    image.putpixel((0, 0), (0, 0, 0, 255))
    image.putpixel((3, 1), (40, 40, 40, 255))
    image.putpixel((1, 1), (0, 0, 0, 0))  # transparent: not a landmark
    path = tmp_path / "shape.png"
    image.save(path)
    mask = load_shape(str(path), 2, 4)
    assert mask.nonzero().tolist() == [[0, 0], [1, 3]]


def test_tensor_shape_is_centred_and_kept():
    source = torch.tensor([[1, 0], [1, 1]])
    mask = load_shape(source, 4, 4)
    assert mask[1:3, 1:3].tolist() == [[True, False], [True, True]]
    assert mask.sum() == 3


def test_named_shape_through_load_shape():
    assert torch.equal(load_shape("dolphin", 30, 40), named_shape("dolphin", 30, 40))


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda tmp: "triangle", "triangle"),
        (lambda tmp: str(tmp / "missing.txt"), "missing.txt"),
        (lambda tmp: _write(tmp / "empty.txt", ""), "empty.txt"),
        (lambda tmp: _write(tmp / "blank.txt", "...\n. .\n"), "blank.txt"),
        (lambda tmp: _write(tmp / "big.txt", "#" * 9), "larger"),
        (lambda tmp: _write(tmp / "broken.png", "not an image"), "broken.png"),
        (lambda tmp: torch.ones(2, 2, 2), r"\[H, W\]"),
        (lambda tmp: torch.ones(9, 2), "9x2"),
        (lambda tmp: torch.zeros(3, 3), "no landmark"),
    ],
)
def test_bad_shapes_raise_value_error_naming_the_value(tmp_path, make, message):
    with pytest.raises(ValueError, match=message):
        load_shape(make(tmp_path), 6, 6)


def _write(path, text: str):
    path.write_text(text)
    return path


def test_zero_shot_test_shapes():
    thin, thick = spiral(40, 40, stroke=1), spiral(40, 40, stroke=3)
    assert thin.sum() > 60 and thick.sum() > 2 * thin.sum()
    assert not has_filled_block(thin) and has_filled_block(thick)
    e_letter = letter("E", 30, 30)
    assert has_filled_block(e_letter, 3) and e_letter.sum() > 100
    with pytest.raises(ValueError, match="'Q'"):
        letter("Q", 30, 30)


def test_zero_shot_names_thin_and_thick_at_40x40():
    thin, thin2 = load_shape("spiral", 40, 40), load_shape("spiral2", 40, 40)
    assert torch.equal(thin, spiral(40, 40, stroke=1, turns=1.75))
    assert not has_filled_block(thin, 2) and has_filled_block(thin2, 2)
    assert not has_filled_block(thin2, 3)
    assert 80 <= thin.sum() <= 130 and thin2.sum() < 150
    letter_f = load_shape("letter_f", 40, 40)
    assert torch.equal(letter_f, letter("F", 40, 40, stroke=3))
    assert has_filled_block(letter_f, 3) and not has_filled_block(letter_f, 4)
    assert letter_f.sum() == 14 * 9  # 14 glyph cells of 3x3
    for name in ZERO_SHOT_NAMES:
        assert load_shape(name, 40, 40).any()


def test_stroke_suffix_of_any_named_shape():
    assert torch.equal(load_shape("x:1", 40, 40), named_shape("x", 40, 40, stroke=1))
    assert torch.equal(load_shape("spiral:3", 40, 40), spiral(40, 40, stroke=3, turns=1.75))
    assert load_shape("letter_e:2", 40, 40).sum() == 18 * 4
    assert load_shape("o:3", 40, 40).sum() > load_shape("o:1", 40, 40).sum()


@pytest.mark.parametrize(
    ("name", "message"),
    [("spiral:0", "'spiral:0'"), ("x:two", "'x:two'"), ("letter_q", "'letter_q'")],
)
def test_bad_named_shape_raises_value_error(name, message):
    with pytest.raises(ValueError, match=message):
        load_shape(name, 40, 40)


def test_formation_env_takes_zero_shot_names():
    env = FormationEnv(
        num_envs=1, height=40, width=40, shape="letter_t", view_radius=2, max_steps=5
    )
    assert env.n_agents == env.n_landmarks == 99
    env.reset()
    assert torch.equal(env.landmark_maps(0)[0], letter("T", 40, 40, stroke=3))
