"""Collector batches to replay transitions: inactive agents are dropped, agent ends are terminal."""

import pytest
import torch
from phalanx.collectors import (
    agent_sequences,
    agent_transitions,
    history_transform,
    make_collector,
    team_sequences,
    team_transitions,
)
from phalanx.envs.battle import BattleEnv
from phalanx.modules import RandomGroupPolicy
from tensordict import TensorDict
from torchrl.envs import TransformedEnv


def group_entries(flag_key, flag, reward=None):
    steps, n = flag.shape
    entries = {
        "observation": torch.arange(steps * n, dtype=torch.uint8)
        .reshape(steps, n, 1, 1, 1)
        .expand(steps, n, 1, 3, 3)
        .clone(),
        "features": torch.arange(steps * n, dtype=torch.float).reshape(steps, n, 1),
        flag_key: flag,
        "done": torch.zeros(steps, n, 1, dtype=torch.bool),
        "terminated": torch.zeros(steps, n, 1, dtype=torch.bool),
    }
    if reward is not None:
        entries["reward"] = reward
    return TensorDict(entries, batch_size=[steps, n])


def formation_batch():
    """3 steps, 3 agents: agent 1 commits during step 0, agent 2 is committed throughout."""
    committed = torch.tensor([[False, False, True], [False, True, True], [False, True, True]])
    next_committed = torch.tensor([[False, True, True], [False, True, True], [True, True, True]])
    current = group_entries("committed", committed)
    current.set("action", torch.arange(9).reshape(3, 3))
    following = group_entries("committed", next_committed, reward=torch.ones(3, 3, 1))
    batch = TensorDict({"team0": current, "next": {"team0": following}}, batch_size=[3])
    return batch.reshape(1, 3)


def test_agent_transitions_drop_inactive_rows_and_end_on_commit():
    rows = agent_transitions(formation_batch(), "team0")
    # active at the start: step 0 agents 0, 1; step 1 agent 0; step 2 agent 0
    assert rows.batch_size == (4,)
    assert rows["agent_index"].tolist() == [0, 1, 0, 0]
    assert rows["action"].tolist() == [0, 1, 3, 6]
    assert rows["observation"].shape == (4, 1, 3, 3)
    assert rows["observation"].dtype == torch.uint8
    assert rows["features"].squeeze(-1).tolist() == [0, 1, 3, 6]
    assert rows["next", "terminated"].squeeze(-1).tolist() == [False, True, False, True]
    assert rows["next", "done"].squeeze(-1).tolist() == [False, True, False, True]
    assert rows["next", "reward"].shape == (4, 1)


def sequence_batch():
    """2 sub-envs, 4 steps, 3 agents; agent 2 of sub-env 0 commits during step 1 and agent 2 of
    sub-env 1 is committed throughout; sub-env 1 starts an episode at step 2; the policy's
    state is ``100 * b + 10 * t + i``."""
    batches = []
    for env in range(2):
        committed = torch.zeros(4, 3, dtype=torch.bool)
        next_committed = torch.zeros(4, 3, dtype=torch.bool)
        if env == 0:
            committed[2:, 2], next_committed[1:, 2] = True, True
        else:
            committed[:, 2], next_committed[:, 2] = True, True
        current = group_entries("committed", committed)
        current.set("action", torch.arange(12).reshape(4, 3) + 100 * env)
        state = 100 * env + 10 * torch.arange(4).view(4, 1) + torch.arange(3).view(1, 3)
        current.set("rnn_state", state.float().unsqueeze(-1).expand(4, 3, 2).clone())
        following = group_entries("committed", next_committed, reward=torch.ones(4, 3, 1))
        is_init = torch.tensor([True, False, env == 1, False]).view(4, 1)
        batches.append(
            TensorDict(
                {"team0": current, "is_init": is_init, "next": {"team0": following}},
                batch_size=[4],
            )
        )
    return torch.stack(batches)


def test_agent_sequences_cut_each_agents_steps_and_keep_the_start_state():
    sequences = agent_sequences(sequence_batch(), "team0", length=2)
    # (sub-env, agent, window): 2 x 3 x 2 = 12, less sub-env 0 agent 2's second window (it is
    # committed there) and sub-env 1 agent 2's two (committed throughout)
    assert sequences.batch_size == (9,)
    assert sequences["observation"].shape == (9, 2, 1, 3, 3)
    assert sequences["action"][:4].tolist() == [[0, 3], [6, 9], [1, 4], [7, 10]]
    assert sequences["agent_index"].tolist() == [0, 0, 1, 1, 2, 0, 0, 1, 1]
    # the state the policy had before each sequence's first step
    assert sequences["rnn_state"][:, 0].tolist() == [0, 20, 1, 21, 2, 100, 120, 101, 121]
    # sub-env 0 agent 2: active at step 0, commits during step 1 (terminal there)
    assert sequences["mask"][4].tolist() == [True, True]
    assert sequences["next", "terminated"][4].squeeze(-1).tolist() == [False, True]
    # sub-env 1 starts an episode at step 2: its second windows start with is_init
    assert sequences["is_init"][[0, 1, 5, 6]].tolist() == [
        [True, False],
        [False, False],
        [True, False],
        [True, False],
    ]


def test_agent_sequences_with_n_step_sum_rewards_inside_each_sequence():
    batch = sequence_batch()
    reward = torch.arange(24, dtype=torch.float).reshape(2, 4, 3, 1)  # 12 b + 3 t + i
    batch.set(("next", "team0", "reward"), reward)
    sequences = agent_sequences(batch, "team0", length=4, n_step=3, gamma=0.5)
    # sub-env 0, agent 0 (always active): windows of 3, 3, then cut by the sequence's end
    agent0 = sequences[0]
    rewards = [0, 3, 6, 9]
    expected = [rewards[t] + 0.5 * rewards[t + 1] + 0.25 * rewards[t + 2] for t in (0, 1)]
    expected += [rewards[2] + 0.5 * rewards[3], rewards[3]]
    assert agent0["next", "reward"].squeeze(-1).tolist() == expected
    assert agent0["steps_to_next_obs"].squeeze(-1).tolist() == [3, 3, 2, 1]
    # step t's next view is the one after step t + K - 1 (steps 2, 3, 3, 3)
    first = sequence_batch()["next", "team0", "features"][0, :, 0, 0]
    assert agent0["next", "features"].squeeze(-1).tolist() == first[[2, 3, 3, 3]].tolist()
    # sub-env 0, agent 2 commits during step 1: its window stops there, terminal
    agent2 = sequences[2]
    assert agent2["steps_to_next_obs"][:2].squeeze(-1).tolist() == [2, 1]
    assert agent2["next", "reward"][:2].squeeze(-1).tolist() == [2 + 0.5 * 5, 5]
    assert agent2["next", "terminated"][:2].squeeze(-1).tolist() == [True, True]


def test_agent_sequences_need_whole_sequences():
    with pytest.raises(ValueError, match="must divide the batch's 4 steps"):
        agent_sequences(sequence_batch(), "team0", length=3)


def test_team_sequences_cut_the_teams_steps_and_keep_every_agents_start_state():
    sequences = team_sequences(sequence_batch(), "team0", length=2)
    # (sub-env, window): 2 x 2, every window with an active agent
    assert sequences.batch_size == (4,)
    assert sequences["team0", "observation"].shape == (4, 2, 3, 1, 3, 3)
    first_actions = [[0, 1, 2], [6, 7, 8], [100, 101, 102], [106, 107, 108]]
    assert sequences["team0", "action"][:, 0].tolist() == first_actions
    # every agent's state before the sequence's first step
    assert sequences["rnn_state"][..., 0].tolist() == [
        [0, 1, 2],
        [20, 21, 22],
        [100, 101, 102],
        [120, 121, 122],
    ]
    assert sequences["team0", "mask"][:, :, 2].tolist() == [
        [True, True],
        [False, False],
        [False, False],
        [False, False],
    ]
    assert sequences["next", "team0", "terminated"][0, :, 2, 0].tolist() == [False, True]
    assert sequences["is_init"].tolist() == [
        [True, False],
        [False, False],
        [True, False],
        [True, False],
    ]
    with pytest.raises(ValueError, match="must divide the batch's 4 steps"):
        team_sequences(sequence_batch(), "team0", length=3)


def test_team_transitions_keep_steps_with_a_mask():
    team = team_transitions(formation_batch(), "team0")
    assert team.batch_size == (3,)
    assert team["team0", "mask"].tolist() == [
        [True, True, False],
        [True, False, False],
        [True, False, False],
    ]
    assert team["next", "team0", "terminated"].shape == (3, 3, 1)
    assert team["next", "team0", "terminated"][0].squeeze(-1).tolist() == [False, True, True]


def test_alive_flag_and_all_inactive_steps():
    alive = torch.tensor([[True, False], [False, False]])
    current = group_entries("alive", alive)
    current.set("action", torch.zeros(2, 2, dtype=torch.long))
    following = group_entries("alive", torch.zeros(2, 2, dtype=torch.bool), torch.ones(2, 2, 1))
    batch = TensorDict({"red": current, "next": {"red": following}}, batch_size=[2])
    assert team_transitions(batch, "red").batch_size == (1,)
    rows = agent_transitions(batch, "red")
    assert rows.batch_size == (1,) and rows["next", "terminated"].item()


def test_collector_batches_count_env_frames():
    env = BattleEnv(num_envs=2, height=8, width=8, n_per_team=2, view_radius=1, max_steps=5, seed=0)
    policy = RandomGroupPolicy(env=env, group="red")
    blue = RandomGroupPolicy(env=env, group="blue")
    collector = make_collector(
        env=env, policy=lambda td: blue(policy(td)), frames_per_batch=8, total_frames=16
    )
    batches = list(collector)
    assert len(batches) == 2
    assert batches[0].batch_size == (2, 4)
    assert batches[0]["red", "observation"].shape == (2, 4, 2, 8, 3, 3)
    rows = agent_transitions(batches[0], "red")
    assert 0 < rows.numel() <= 16
    collector.shutdown()
    with pytest.raises(ValueError, match="multiple of the env batch size 2"):
        make_collector(env=env, policy=policy, frames_per_batch=7, total_frames=14)


def test_history_transform_stacks_previous_frame_as_channels():
    base = BattleEnv(
        num_envs=2, height=8, width=8, n_per_team=2, view_radius=1, max_steps=4, seed=0
    )
    env = TransformedEnv(base, history_transform(groups=list(base.group_map)))
    assert env.full_observation_spec["red", "observation"].shape == (2, 2, 16, 3, 3)
    rollout = env.rollout(3, break_when_any_done=False)
    views = rollout["red", "observation"]
    # channels 0..7 hold o_{t-1}, 8..15 hold o_t; at reset both are the first frame
    assert torch.equal(views[:, 0, :, :8], views[:, 0, :, 8:])
    assert torch.equal(views[:, 1, :, :8], views[:, 0, :, 8:])
    assert torch.equal(views[:, 2, :, :8], views[:, 1, :, 8:])
    with pytest.raises(ValueError, match="n_frames"):
        history_transform(groups=["red"], n_frames=0)


def _one_agent_batch(rewards: list[float], dones: list[bool]) -> TensorDict:
    """A ``[1, T]`` batch of one formation-like agent: observation t, features t, the reward
    and done of each step; the agent never commits (``committed`` False)."""
    steps = len(rewards)
    time = torch.arange(steps, dtype=torch.float32).view(1, steps, 1, 1)
    group = {
        "observation": time.view(1, steps, 1, 1, 1, 1).expand(1, steps, 1, 1, 2, 2).clone(),
        "features": time.clone(),
        "action": torch.zeros(1, steps, 1, dtype=torch.int64),
        "committed": torch.zeros(1, steps, 1, dtype=torch.bool),
    }
    done = torch.tensor(dones).view(1, steps, 1, 1)
    following = {
        "observation": group["observation"] + 1,
        "features": group["features"] + 1,
        "committed": torch.zeros(1, steps, 1, dtype=torch.bool),
        "reward": torch.tensor(rewards).view(1, steps, 1, 1),
        "done": done,
        "terminated": done,
    }
    return TensorDict({"team0": group, "next": {"team0": following}}, batch_size=[1, steps])


def test_n_step_returns_stop_at_the_agents_end_and_at_the_batch_end() -> None:
    batch = _one_agent_batch([1.0, 2.0, 3.0, 4.0], [False, False, True, False])
    out = agent_transitions(batch, "team0", n_step=3, gamma=0.5)
    # t0: 1 + 0.5 * 2 + 0.25 * 3 (the agent's episode ends at t2); t1: 2 + 0.5 * 3; t2: 3;
    # t3: 4 (the batch ends).
    assert out.get(("next", "reward")).flatten().tolist() == [2.75, 3.5, 3.0, 4.0]
    assert out.get("steps_to_next_obs").flatten().tolist() == [3, 2, 1, 1]
    # the bootstrap reads the next observation of the window's last step, and its done
    assert out.get(("next", "features")).flatten().tolist() == [3.0, 3.0, 3.0, 4.0]
    assert out.get(("next", "observation"))[:, 0, 0, 0].tolist() == [3.0, 3.0, 3.0, 4.0]
    assert out.get(("next", "done")).flatten().tolist() == [True, True, True, False]
    assert out.get("features").flatten().tolist() == [0.0, 1.0, 2.0, 3.0]


def test_one_step_is_the_plain_transition() -> None:
    batch = _one_agent_batch([1.0, 2.0, 3.0], [False, True, False])
    plain, one = agent_transitions(batch, "team0"), agent_transitions(batch, "team0", n_step=1)
    assert (plain == one).all() and "steps_to_next_obs" not in plain
    two = agent_transitions(batch, "team0", n_step=2, gamma=0.9)
    assert two.get(("next", "reward")).flatten().tolist() == pytest.approx([2.8, 2.0, 3.0])


def _two_agent_batch(dones: list[bool]) -> TensorDict:
    """A ``[1, 4]`` batch of two agents: agent 0 earns 1 a step and commits at step 1, agent 1
    earns 2 a step and never commits; ``dones`` are the episode's ends."""
    steps = 4
    time = torch.arange(steps, dtype=torch.float32).view(1, steps, 1, 1).expand(1, steps, 2, 1)
    committed = torch.tensor([[False, False], [False, False], [True, False], [True, False]])
    next_committed = torch.tensor([[False, False], [True, False], [True, False], [True, False]])
    done = torch.tensor(dones).view(1, steps, 1, 1).expand(1, steps, 2, 1)
    group = {
        "observation": time.reshape(1, steps, 2, 1, 1, 1).expand(1, steps, 2, 1, 2, 2).clone(),
        "features": time.clone(),
        "action": torch.zeros(1, steps, 2, dtype=torch.int64),
        "committed": committed.unsqueeze(0),
    }
    following = {
        "observation": group["observation"] + 1,
        "features": time + 1,
        "committed": next_committed.unsqueeze(0),
        "reward": torch.tensor([1.0, 2.0]).view(1, 1, 2, 1).expand(1, steps, 2, 1).clone(),
        "done": done.clone(),
        "terminated": done.clone(),
    }
    return TensorDict({"team0": group, "next": {"team0": following}}, batch_size=[1, steps])


def test_team_n_step_windows_are_the_teams_and_rewards_stop_at_each_agents_end() -> None:
    out = team_transitions(_two_agent_batch([False] * 4), "team0", n_step=3, gamma=0.5)
    reward = out.get(("next", "team0", "reward")).squeeze(-1)
    # agent 0 commits at step 1: 1 + 0.5 at t0, then its own reward only; agent 1 earns on
    assert reward[:, 0].tolist() == [1.5, 1.0, 1.0, 1.0]
    assert reward[:, 1].tolist() == [3.5, 3.5, 3.0, 2.0]
    # one window per team step (cut by the batch's end), the same next step for both agents
    steps = out.get(("team0", "steps_to_next_obs")).squeeze(-1)
    assert steps.tolist() == [[3, 3], [3, 3], [2, 2], [1, 1]]
    following = out.get(("next", "team0", "features")).squeeze(-1)
    assert following.tolist() == [[3.0, 3.0], [4.0, 4.0], [4.0, 4.0], [4.0, 4.0]]
    # agent 0's transitions are terminal once it committed, agent 1's not
    done = out.get(("next", "team0", "terminated")).squeeze(-1)
    assert done[:, 0].all() and not done[:, 1].any()


def test_team_n_step_windows_stop_where_the_episode_ends() -> None:
    out = team_transitions(
        _two_agent_batch([False, False, True, False]), "team0", n_step=3, gamma=0.5
    )
    assert out.get(("team0", "steps_to_next_obs"))[:, 0, 0].tolist() == [3, 2, 1, 1]
    assert out.get(("next", "team0", "reward"))[:, 1, 0].tolist() == [3.5, 3.0, 2.0, 2.0]
    one = team_transitions(_two_agent_batch([False] * 4), "team0", n_step=1)
    plain = team_transitions(_two_agent_batch([False] * 4).reshape(-1), "team0")
    assert (one == plain).all() and ("team0", "steps_to_next_obs") not in one.keys(True)


def test_n_step_needs_a_time_axis() -> None:
    batch = _one_agent_batch([1.0, 2.0], [False, False]).reshape(-1)
    with pytest.raises(ValueError, match=r"n-step returns need a \[B, T\] collector batch"):
        agent_transitions(batch, "team0", n_step=2, gamma=0.9)
