"""Test-wide settings: one torch thread (the CI machine has two cores), CPU only; and the
corridor env of the learner tests.

The corridor: ``n`` agents start in cells 0..2 of a corridor of ``length`` cells; action 4
moves right, 3 left, 0 stays, 1/2 do nothing. Staying on the last cell commits the agent (+10,
done for it); every uncommitted agent gets -0.05 a step. View radius 1 (``[B, n, 2, 3, 3]``:
goal, walls), features ``[B, n, 2]`` (position / length, 1).
"""

import os

import pytest
import torch
from phalanx.envs.base import GridEnvBase
from tensordict import TensorDict

os.environ.setdefault("CUDA_VISIBLE_DEVICES", "")
torch.set_num_threads(1)


@pytest.fixture(autouse=True)
def _seed_torch():
    torch.manual_seed(0)


class CorridorEnv(GridEnvBase):
    def __init__(self, *, num_envs=4, n_agents=2, length=5, max_steps=15, seed=0):
        super().__init__(
            num_envs=num_envs,
            groups={"team0": n_agents},
            n_channels=2,
            view_radius=1,
            n_features=2,
            n_actions=5,
            flag_key="committed",
            root_metrics=("coverage",),
            seed=seed,
        )
        self.n_agents, self.length, self.max_steps = n_agents, length, max_steps
        shape = (num_envs, n_agents)
        self.pos = torch.zeros(shape, dtype=torch.long)
        self.committed = torch.zeros(shape, dtype=torch.bool)
        self.steps = torch.zeros(num_envs, dtype=torch.long)

    def _observe(self, reward, terminated, truncated):
        offsets = torch.arange(-1, 2)
        cells = self.pos[..., None] + offsets
        view = torch.zeros(*self.pos.shape, 2, 3, 3, dtype=torch.uint8)
        view[..., 0, 1, :] = (cells == self.length - 1).to(torch.uint8)
        view[..., 1, 0, :] = 1
        view[..., 1, 2, :] = 1
        view[..., 1, 1, :] = ((cells < 0) | (cells >= self.length)).to(torch.uint8)
        features = torch.stack(
            [self.pos.float() / self.length, torch.ones_like(self.pos, dtype=torch.float)], -1
        )
        agent_done = (self.committed | terminated[:, None] | truncated[:, None])[..., None]
        agent_terminated = (self.committed | terminated[:, None])[..., None]
        return TensorDict(
            {
                "team0": TensorDict(
                    observation=view,
                    features=features,
                    committed=self.committed.clone(),
                    reward=reward[..., None],
                    done=agent_done,
                    terminated=agent_terminated,
                    truncated=(truncated[:, None] & ~self.committed)[..., None],
                    batch_size=self.pos.shape,
                ),
                "coverage": self.committed.float().mean(-1),
                "done": (terminated | truncated)[:, None],
                "terminated": terminated[:, None],
                "truncated": truncated[:, None],
            },
            batch_size=self.batch_size,
        )

    def _reset(self, tensordict):
        mask = self.reset_mask(tensordict)
        start = torch.randint(0, 3, self.pos.shape, generator=self.generator)
        self.pos = torch.where(mask[:, None], start, self.pos)
        self.committed = self.committed & ~mask[:, None]
        self.steps = torch.where(mask, 0, self.steps)
        none = torch.zeros(self.num_envs, dtype=torch.bool)
        out = self._observe(torch.zeros(self.pos.shape), none, none)
        out.exclude(("team0", "reward"), inplace=True)
        return out

    def _step(self, tensordict):
        action = tensordict.get(("team0", "action"))
        moving = ~self.committed
        commit = moving & (action == 0) & (self.pos == self.length - 1)
        delta = (action == 4).long() - (action == 3).long()
        self.pos = (self.pos + delta * moving).clamp(0, self.length - 1)
        reward = -0.05 * moving.float() + 10.0 * commit.float()
        self.committed = self.committed | commit
        self.steps = self.steps + 1
        terminated = self.committed.all(-1)
        truncated = (self.steps >= self.max_steps) & ~terminated
        return self._observe(reward, terminated, truncated)


@pytest.fixture
def corridor_env():
    return CorridorEnv()


@pytest.fixture
def make_corridor():
    return CorridorEnv
