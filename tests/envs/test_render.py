"""Rendering: pixel colours of a known layout, GIF writing, rollout recording."""

import numpy as np
import pytest
import torch
from phalanx.envs.base import GridEnvBase
from phalanx.envs.render import (
    COMMITTED_SHADE,
    DOT_COLOR,
    FLOOR_COLOR,
    NOTCH_COLOR,
    TEAM_COLORS,
    WALL_COLOR,
    auto_cell,
    draw_grid,
    record_rollout,
    save_gif,
)
from PIL import Image
from tensordict import TensorDict
from tensordict.nn import TensorDictModule

CELL = 10
RED, BLUE = TEAM_COLORS[0], TEAM_COLORS[1]


def pixel(image: np.ndarray, row: int, col: int, d_row: int, d_col: int) -> np.ndarray:
    """Colour at offset (d_row, d_col) inside cell (row, col)."""
    return image[row * CELL + d_row, col * CELL + d_col].astype(np.float64)


@pytest.fixture
def layout() -> dict:
    walls = np.zeros((4, 5), dtype=bool)
    walls[0, 0] = True
    red_goal = np.zeros((4, 5), dtype=bool)
    red_goal[3, 4] = True
    blue_goal = np.zeros((4, 5), dtype=bool)
    blue_goal[3, 3] = True
    return {
        "walls": walls,
        "landmarks": [red_goal, blue_goal],
        # red facing up, blue facing right, red committed facing down, a dead blue agent
        "positions": np.array([[1, 1], [1, 3], [2, 2], [2, 4]]),
        "teams": np.array([0, 1, 0, 1]),
        "committed": np.array([False, False, True, False]),
        "alive": np.array([True, True, True, False]),
        "facing": np.array([0, 1, 2, 3]),
        "cell": CELL,
    }


def test_image_shape_and_dtype(layout):
    image = draw_grid(**layout)
    assert image.shape == (4 * CELL, 5 * CELL, 3)
    assert image.dtype == np.uint8


def test_walls_floor_and_landmarks(layout):
    image = draw_grid(**layout)
    np.testing.assert_array_equal(pixel(image, 0, 0, 5, 5), WALL_COLOR)
    np.testing.assert_array_equal(pixel(image, 0, 3, 5, 5), FLOOR_COLOR)
    red_tint, blue_tint = pixel(image, 3, 4, 5, 5), pixel(image, 3, 3, 5, 5)
    assert red_tint.min() > 150 and red_tint[0] > red_tint[2]
    assert blue_tint.min() > 150 and blue_tint[2] > blue_tint[0]


def test_team_colours_and_gap_between_cells(layout):
    image = draw_grid(**layout)
    np.testing.assert_array_equal(pixel(image, 1, 1, 7, 5), RED)
    np.testing.assert_array_equal(pixel(image, 1, 3, 5, 2), BLUE)
    # the one-pixel inset keeps neighbouring agents apart
    np.testing.assert_array_equal(pixel(image, 1, 1, 0, 0), FLOOR_COLOR)


def test_committed_agent_is_darker_with_white_dot(layout):
    image = draw_grid(**layout)
    np.testing.assert_array_equal(pixel(image, 2, 2, 5, 5), DOT_COLOR)
    np.testing.assert_allclose(pixel(image, 2, 2, 2, 2), np.rint(RED * COMMITTED_SHADE))


def test_facing_notch_sits_on_the_facing_edge(layout):
    image = draw_grid(**layout)
    # up: top edge dark, bottom edge red
    np.testing.assert_array_equal(pixel(image, 1, 1, 1, 5), NOTCH_COLOR)
    np.testing.assert_array_equal(pixel(image, 1, 1, 8, 5), RED)
    # right: right edge dark, left edge blue
    np.testing.assert_array_equal(pixel(image, 1, 3, 5, 8), NOTCH_COLOR)
    np.testing.assert_array_equal(pixel(image, 1, 3, 5, 1), BLUE)
    # down
    np.testing.assert_array_equal(pixel(image, 2, 2, 8, 5), NOTCH_COLOR)
    np.testing.assert_array_equal(pixel(image, 2, 2, 1, 5), np.rint(RED * COMMITTED_SHADE))


def test_dead_agents_are_not_drawn(layout):
    image = draw_grid(**layout)
    np.testing.assert_array_equal(pixel(image, 2, 4, 5, 5), FLOOR_COLOR)


def test_low_hp_fades_toward_white(layout):
    layout["hp"] = np.array([0.0, 1.0, 1.0, 1.0])
    image = draw_grid(**layout)
    faded = pixel(image, 1, 1, 7, 5)
    assert (faded >= RED).all() and faded.sum() > RED.sum() + 100


def test_torch_tensors_are_accepted(layout):
    as_tensors = {
        key: torch.as_tensor(value) if isinstance(value, np.ndarray) else value
        for key, value in layout.items()
    }
    np.testing.assert_array_equal(draw_grid(**as_tensors), draw_grid(**layout))


def test_auto_cell_size():
    assert auto_cell(10, 10) == 40
    assert auto_cell(150, 150) == 4
    assert auto_cell(100, 600) == 2
    assert auto_cell(10, 1000) == 2
    image = draw_grid(walls=np.zeros((20, 150), bool), landmarks=[], positions=[], teams=[])
    assert image.shape == (80, 600, 3)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"teams": np.array([0, 1])}, "teams"),
        ({"positions": np.array([[1, 1], [1, 3], [2, 2], [9, 0]])}, r"\[9, 0\]"),
        ({"teams": np.array([0, 1, 12, 0])}, "team index 12"),
        ({"cell": 0}, "cell"),
        ({"walls": np.zeros(5, bool)}, "walls"),
        ({"landmarks": [np.zeros((3, 3), bool)]}, r"landmarks\[0\]"),
        ({"facing": np.array([0, 1, 5, 0])}, "facing"),
    ],
)
def test_bad_input_is_a_clear_value_error(layout, change, message):
    layout["alive"] = None
    with pytest.raises(ValueError, match=message):
        draw_grid(**{**layout, **change})


def test_save_gif_writes_every_frame_and_loops(tmp_path, layout):
    frames = []
    for step in range(3):
        layout["positions"] = layout["positions"].copy()
        layout["positions"][0] = [1 + step % 2, step]
        frames.append(draw_grid(**layout))
    path = tmp_path / "episode.gif"
    save_gif(frames, path, fps=5)
    with Image.open(path) as gif:
        assert gif.n_frames == 3
        assert gif.info["loop"] == 0
        assert gif.info["duration"] == 200
        gif.seek(2)
        np.testing.assert_array_equal(np.asarray(gif.convert("RGB")), frames[2])


def test_save_gif_rejects_empty_and_mismatched_frames(tmp_path):
    with pytest.raises(ValueError, match="at least one frame"):
        save_gif([], tmp_path / "x.gif")
    frames = [np.zeros((4, 4, 3), np.uint8), np.zeros((5, 4, 3), np.uint8)]
    with pytest.raises(ValueError, match="frame 1"):
        save_gif(frames, tmp_path / "x.gif")


class CountdownEnv(GridEnvBase):
    """One agent walking right on a 1 x ``length`` strip; the episode ends at the last cell.

    Sub-env ``i`` starts at column ``starts[i]``; stepping a finished sub-env is an error.
    """

    def __init__(self, length: int = 6, starts: tuple[int, ...] = (0, 0)) -> None:
        num_envs = len(starts)
        super().__init__(
            num_envs=num_envs,
            groups={"team0": 1},
            n_channels=1,
            view_radius=0,
            n_features=1,
            n_actions=2,
            flag_key="committed",
            root_metrics=(),
        )
        self.length = length
        self._starts = torch.tensor(starts)
        self._col = self._starts.clone()

    def _output(self, reward: torch.Tensor | None) -> TensorDict:
        finished = (self._col == self.length - 1).view(-1, 1)
        group = {
            "observation": torch.zeros(self.num_envs, 1, 1, 1, 1, dtype=torch.uint8),
            "features": self._col.view(-1, 1, 1).float(),
            "committed": torch.zeros(self.num_envs, 1, dtype=torch.bool),
            "done": finished.unsqueeze(-1),
            "terminated": finished.unsqueeze(-1),
            "truncated": torch.zeros(self.num_envs, 1, 1, dtype=torch.bool),
        }
        if reward is not None:
            group["reward"] = reward
        out = {"team0": TensorDict(group, batch_size=(self.num_envs, 1))}
        out.update(done=finished, terminated=finished, truncated=torch.zeros_like(finished))
        return TensorDict(out, batch_size=self.batch_size)

    def _reset(self, tensordict=None, **kwargs):
        mask = self.reset_mask(tensordict)
        self._col[mask] = self._starts[mask]
        return self._output(None)

    def _step(self, tensordict):
        if (self._col == self.length - 1).any():
            raise RuntimeError("stepped a finished sub-env without resetting it")
        self._col = (self._col + tensordict.get(("team0", "action")).view(-1)).clamp(
            max=self.length - 1
        )
        return self._output(torch.zeros(self.num_envs, 1, 1))

    def render(self, env_index: int = 0) -> np.ndarray:
        position = np.array([[0, int(self._col[env_index])]])
        walls = np.zeros((1, self.length), bool)
        return draw_grid(walls=walls, landmarks=[], positions=position, teams=[0], cell=4)


def walk_right(action: torch.Tensor) -> torch.Tensor:
    return torch.ones_like(action)


def test_record_rollout_follows_the_policy_and_stops_at_done():
    env = CountdownEnv(starts=(3, 0))  # sub-env 0 ends (and is reset) twice on the way
    policy = TensorDictModule(
        walk_right, in_keys=[("team0", "action")], out_keys=[("team0", "action")]
    )
    frames = record_rollout(env, policy, steps=20, env_index=1)
    assert len(frames) == 6  # reset frame + 5 steps to reach the last cell
    columns = [int(np.nonzero(frame[2, :, 0] == RED[0])[0][0]) // 4 for frame in frames]
    assert columns == [0, 1, 2, 3, 4, 5]


def test_record_rollout_random_actions_respects_step_budget():
    frames = record_rollout(CountdownEnv(length=1000), None, steps=7)
    assert len(frames) == 8
    assert all(frame.shape == (4, 4000, 3) for frame in frames)


def test_record_rollout_rejects_bad_env_index():
    with pytest.raises(ValueError, match="env_index 5"):
        record_rollout(CountdownEnv(), None, steps=1, env_index=5)
