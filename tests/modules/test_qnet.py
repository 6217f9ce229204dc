"""Q-networks: dueling head, shared / per-agent / joint shapes, extra agents, decentralization."""

import pytest
import torch
from phalanx.modules import (
    AgentMeanNet,
    DuelingHead,
    GRUCell,
    HeadFineTuner,
    MultiAgentQNet,
    decentralize,
)
from tensordict import TensorDict

CHANNELS, SIDE, FEATURES, ACTIONS = 3, 5, 4, 5


def make_net(n_agents=3, share_params=True, centralized=False, trunk="mlp", dueling=False):
    return MultiAgentQNet(
        n_agents=n_agents,
        in_channels=CHANNELS,
        view_size=SIDE,
        n_features=FEATURES,
        n_actions=ACTIONS,
        share_params=share_params,
        centralized=centralized,
        trunk=trunk,
        hidden_sizes=(16,),
        channels=(4,),
        dueling=dueling,
    )


def inputs(batch, n_agents):
    observation = torch.randint(0, 2, (batch, n_agents, CHANNELS, SIDE, SIDE), dtype=torch.uint8)
    return observation, torch.randn(batch, n_agents, FEATURES)


def test_dueling_head_is_value_plus_centred_advantage():
    head = DuelingHead(in_features=6, n_actions=4, n_slots=2)
    hidden = torch.randn(3, 6)
    value = head.value(hidden).reshape(3, 2, 1)
    advantage = head.advantage(hidden).reshape(3, 2, 4)
    expected = value + advantage - advantage.mean(-1, keepdim=True)
    torch.testing.assert_close(head(hidden), expected.reshape(3, 8))
    per_slot = head(hidden).reshape(3, 2, 4)
    torch.testing.assert_close(per_slot.mean(-1, keepdim=True), value)


@pytest.mark.parametrize("trunk", ["mlp", "cnn"])
@pytest.mark.parametrize("dueling", [False, True])
@pytest.mark.parametrize("share_params,centralized", [(True, False), (False, False), (True, True)])
def test_output_shape(trunk, dueling, share_params, centralized):
    net = make_net(share_params=share_params, centralized=centralized, trunk=trunk, dueling=dueling)
    observation, features = inputs(2, 3)
    assert net(observation, features).shape == (2, 3, ACTIONS)
    assert net(observation[0], features[0]).shape == (3, ACTIONS)


def test_shared_net_is_the_same_function_for_every_agent():
    net = make_net(share_params=True)
    observation, features = inputs(2, 3)
    observation[:, 1], features[:, 1] = observation[:, 0], features[:, 0]
    q_values = net(observation, features)
    torch.testing.assert_close(q_values[:, 0], q_values[:, 1])


def test_per_agent_params_differ_and_are_vmapped():
    net = make_net(share_params=False)
    weight = net.params["body", "0", "kernel"]
    assert weight.shape[0] == 3
    assert not torch.allclose(weight[0], weight[1])
    observation, features = inputs(2, 3)
    observation[:, 1], features[:, 1] = observation[:, 0], features[:, 0]
    q_values = net(observation, features)
    assert not torch.allclose(q_values[:, 0], q_values[:, 1])
    single = net.get_stateful_net()
    for agent in range(3):
        with net.params[agent].to_module(single):
            expected = single(observation[:, agent].float(), features[:, agent])
        torch.testing.assert_close(q_values[:, agent], expected)


def test_more_eval_agents_than_trained_use_network_i_mod_n():
    net = make_net(n_agents=3, share_params=False)
    observation, features = inputs(2, 7)
    observation[:, 3:6], features[:, 3:6] = observation[:, 0:3], features[:, 0:3]
    observation[:, 6], features[:, 6] = observation[:, 0], features[:, 0]
    q_values = net(observation, features)
    assert q_values.shape == (2, 7, ACTIONS)
    torch.testing.assert_close(q_values[:, 3:6], q_values[:, 0:3])
    torch.testing.assert_close(q_values[:, 6], q_values[:, 0])


def test_joint_net_reads_every_agent_view():
    net = make_net(centralized=True)
    observation, features = inputs(1, 3)
    before = net(observation, features)
    features[:, 2] += 1.0
    after = net(observation, features)
    assert not torch.allclose(before[:, 0], after[:, 0])


def test_joint_net_needs_its_team_size():
    net = make_net(n_agents=3, centralized=True)
    with pytest.raises(ValueError, match="n_agents=3"):
        net(*inputs(2, 4))


def test_wrong_input_shape_names_the_contract():
    net = make_net()
    observation, features = inputs(2, 3)
    with pytest.raises(ValueError, match=r"\(\*B, n_agents, C, H, W\)"):
        net(observation[..., :4], features)
    with pytest.raises(ValueError, match="centralized=True needs share_params=True"):
        make_net(share_params=False, centralized=True)
    with pytest.raises(ValueError, match="trunk"):
        make_net(trunk="rnn")


@pytest.mark.parametrize("dueling", [False, True])
def test_decentralize_freezes_body_and_finetunes_a_fresh_head(dueling):
    joint = make_net(centralized=True, trunk="cnn", dueling=dueling)
    joint_state = TensorDict.from_module(joint).clone()
    student = decentralize(joint, n_actions=7)
    assert student(*inputs(2, 5)).shape == (2, 5, 7)
    trainable = {name for name, p in student.named_parameters() if p.requires_grad}
    assert trainable and all(name.startswith("net.head.") for name in trainable)
    student = decentralize(joint)
    tuner = HeadFineTuner(student=student, teacher=joint, lr=1e-2)
    observation, features = inputs(16, 3)
    body_before = TensorDict.from_module(student.net.body).clone()
    active = torch.ones(16, 3, dtype=torch.bool)
    active[:, 2] = False
    losses = [tuner.step(observation, features, active) for _ in range(60)]
    assert losses[-1] < 0.5 * losses[0]
    assert (TensorDict.from_module(student.net.body) == body_before).all()
    assert (TensorDict.from_module(joint) == joint_state).all()


@pytest.mark.parametrize("dueling", [False, True])
def test_least_squares_head_is_the_exact_fit_and_beats_adam(dueling):
    joint = make_net(centralized=True, trunk="cnn", dueling=dueling)
    observation, features = inputs(16, 3)
    active = torch.ones(16, 3, dtype=torch.bool)
    active[:, 2] = False
    # a teacher the student's head can match exactly: a linear map of the student's features
    student = decentralize(joint)
    hidden = student.features_of(observation, features)
    kernel = torch.randn(hidden.shape[-1], ACTIONS, generator=torch.Generator().manual_seed(1))

    def linear_teacher(observation, features):
        return student.features_of(observation, features) @ kernel + 0.5

    exact = HeadFineTuner(student=student, teacher=linear_teacher)
    error = exact.solve([(observation, features, active)], ridge=1e-9)
    assert error < 1e-6
    torch.testing.assert_close(
        student(observation, features)[active],
        linear_teacher(observation, features)[active],
        atol=1e-3,
        rtol=1e-3,
    )
    # against the real joint teacher: no worse than many Adam steps on the same rows
    fitted, stepped = decentralize(joint), decentralize(joint)
    lstsq = HeadFineTuner(student=fitted, teacher=joint).solve([(observation, features, active)])
    adam = HeadFineTuner(student=stepped, teacher=joint, lr=1e-2)
    for _ in range(200):
        adam.step(observation, features, active)
    assert lstsq <= adam.step(observation, features, active) + 1e-6
    nobody = HeadFineTuner(student=fitted, teacher=joint)
    with pytest.raises(ValueError, match="at least one active agent"):
        nobody.solve([(observation, features, torch.zeros_like(active))])


def test_decentralized_agent_sees_only_its_own_view():
    joint = make_net(centralized=True)
    student = decentralize(joint)
    observation, features = inputs(1, 3)
    before = student(observation, features)
    features[:, 2] += 1.0
    observation[:, 2] = 1 - observation[:, 2]
    after = student(observation, features)
    torch.testing.assert_close(before[:, :2], after[:, :2])
    assert not torch.allclose(before[:, 2], after[:, 2])


@pytest.mark.parametrize("share_params,centralized", [(True, False), (False, False), (True, True)])
def test_vector_observations_are_one_by_one_planes(share_params, centralized):
    net = MultiAgentQNet(
        n_agents=2,
        in_channels=6,
        view_size=1,
        n_features=1,
        n_actions=ACTIONS,
        share_params=share_params,
        centralized=centralized,
        hidden_sizes=(8,),
    )
    vector, features = torch.randn(4, 2, 6), torch.randn(4, 2, 1)
    q_values = net(vector, features)
    assert q_values.shape == (4, 2, ACTIONS)
    torch.testing.assert_close(q_values, net(vector[..., None, None], features))


def test_cnn_trunk_on_a_vector_observation_is_the_mlp_trunk():
    """A 1x1 view has nothing to convolve: ``trunk=cnn`` builds the flattening trunk there (the
    joint net's first layer then sees every input at full initial scale), and keeps its
    convolutions on real views."""
    vector_net = MultiAgentQNet(
        n_agents=3,
        in_channels=6,
        view_size=1,
        n_features=1,
        n_actions=ACTIONS,
        share_params=True,
        centralized=True,
        trunk="cnn",
        hidden_sizes=(8,),
    )
    layers = list(vector_net._empty_net.modules())
    assert not any(isinstance(layer, torch.nn.Conv2d) for layer in layers)
    first = vector_net._empty_net.body[0]
    assert first.in_features == 3 * 6 + 3 * 1
    view_net = make_net(trunk="cnn")
    assert any(isinstance(layer, torch.nn.Conv2d) for layer in view_net._empty_net.modules())


def test_identical_init_starts_every_agent_from_the_same_weights():
    net = MultiAgentQNet(
        n_agents=3,
        in_channels=CHANNELS,
        view_size=SIDE,
        n_features=FEATURES,
        n_actions=ACTIONS,
        share_params=False,
        centralized=False,
        hidden_sizes=(16,),
        identical_init=True,
    )
    for value in net.params.values(True, True):
        assert torch.equal(value[0], value[1]) and torch.equal(value[0], value[2])
    observation, features = inputs(2, 3)
    q_values = net(observation, features).sum()
    q_values.backward()
    assert net.params["body", "0", "kernel"].grad.shape[0] == 3


@pytest.mark.parametrize("team", [7, 9])  # not a multiple of the 3 networks, and one
def test_extra_agents_use_network_i_mod_n(team):
    net = make_net(n_agents=3, share_params=False)
    observation, features = inputs(2, team)
    q_values = net(observation, features)
    assert q_values.shape == (2, team, ACTIONS)
    single = net.get_stateful_net()
    for agent in range(team):
        with net.params.data[agent % 3].to_module(single):
            expected = single(observation[:, agent].float(), features[:, agent])
        torch.testing.assert_close(q_values[:, agent], expected)


def test_extra_agents_can_use_the_mean_network():
    net = make_net(n_agents=3, share_params=False)
    net.extra_agents = "mean"
    observation, features = inputs(2, 5)
    observation[:, 4], features[:, 4] = observation[:, 3], features[:, 3]
    q_values = net(observation, features)
    torch.testing.assert_close(q_values[:, :3], net(observation[:, :3], features[:, :3]))
    torch.testing.assert_close(q_values[:, 3], q_values[:, 4])
    single = net.get_stateful_net()
    mean = net.params.data.apply(lambda p: p.mean(0), batch_size=[])
    with mean.to_module(single):
        expected = single(observation[:, 3].float(), features[:, 3])
    torch.testing.assert_close(q_values[:, 3], expected)
    with pytest.raises(ValueError, match="'average'"):
        MultiAgentQNet(
            n_agents=2,
            in_channels=1,
            view_size=1,
            n_features=1,
            n_actions=2,
            share_params=False,
            centralized=False,
            extra_agents="average",
        )


@pytest.mark.parametrize("team", [2, 3, 5])  # fewer, as many and more agents than networks
def test_agent_mean_net_runs_every_agent_on_the_mean_weights(team):
    net = make_net(n_agents=3, share_params=False)
    with torch.no_grad():
        for value in net.params.values(True, True):
            value.add_(torch.randn_like(value))  # the agents' networks differ
    observation, features = inputs(2, team)
    q_values = AgentMeanNet(net)(observation, features)
    single = net.get_stateful_net()
    mean = net.params.data.apply(lambda p: p.mean(0), batch_size=[])
    with mean.to_module(single):
        expected = single(observation.float(), features)
    torch.testing.assert_close(q_values, expected)
    assert not torch.allclose(q_values, net(observation, features)[:, :team])
    with pytest.raises(ValueError, match="per-agent nets"):
        AgentMeanNet(make_net(share_params=True))(observation, features)


def test_gru_cell_matches_torch_gru_cell():
    cell, reference = GRUCell(6, 4), torch.nn.GRUCell(6, 4)
    with torch.no_grad():
        reference.weight_ih.copy_(cell.input_gates.kernel.t())
        reference.bias_ih.copy_(cell.input_gates.bias)
        reference.weight_hh.copy_(cell.hidden_gates.kernel.t())
        reference.bias_hh.copy_(cell.hidden_gates.bias)
    inputs, state = torch.randn(5, 6), torch.randn(5, 4)
    torch.testing.assert_close(cell(inputs, state), reference(inputs, state))


def make_recurrent_net(share_params, trunk="mlp", frames=3, n_agents=3):
    return MultiAgentQNet(
        n_agents=n_agents, in_channels=CHANNELS * frames, view_size=SIDE, n_features=FEATURES,
        n_actions=ACTIONS, share_params=share_params, centralized=False, trunk=trunk,
        hidden_sizes=(8, 16), channels=(4,), frames=frames, recurrent=True,
    )  # fmt: skip


@pytest.mark.parametrize("trunk", ["mlp", "cnn"])
@pytest.mark.parametrize("share_params", [True, False])
def test_recurrent_net_unrolls_a_gru_over_the_frames_oldest_first(trunk, share_params):
    frames, n_agents = 3, 3
    net = make_recurrent_net(share_params, trunk, frames, n_agents)
    shape = (2, n_agents, CHANNELS * frames, SIDE, SIDE)
    observation = torch.randint(0, 2, shape, dtype=torch.uint8)
    features = torch.randn(2, n_agents, FEATURES)
    q_values = net(observation, features)
    assert q_values.shape == (2, n_agents, ACTIONS)
    single = net.get_stateful_net()
    for agent in range(n_agents):
        params = net.params if share_params else net.params[agent]
        with params.to_module(single):
            view = observation[:, agent].float().unflatten(1, (frames, CHANNELS))
            state = torch.zeros(2, 8)
            for frame in (2, 1, 0):  # newest first in the view: the GRU reads frame 2 first
                state = single.recurrent(single.trunk(view[:, frame]), state)
            expected = single.head(single.body(torch.cat([state, features[:, agent]], -1)))
        torch.testing.assert_close(q_values[:, agent], expected)


def test_recurrent_net_reads_the_oldest_frame_and_trains_its_gru():
    net = make_recurrent_net(share_params=False)
    observation, features = inputs(2, 3)
    observation = torch.cat([observation, observation, observation], 2)
    changed = observation.clone()
    changed[:, :, -CHANNELS:] = 1 - changed[:, :, -CHANNELS:]
    assert not torch.allclose(net(observation, features), net(changed, features))
    net(observation, features).square().sum().backward()
    for name in ("input_gates", "hidden_gates"):
        grad = net.params["recurrent", name, "kernel"].grad
        assert grad is not None and grad.abs().sum() > 0


def test_recurrent_net_refuses_joint_mode_and_a_frame_count_that_does_not_divide():
    with pytest.raises(ValueError, match="recurrent=True unrolls one agent's frames"):
        MultiAgentQNet(
            n_agents=2, in_channels=6, view_size=SIDE, n_features=FEATURES, n_actions=ACTIONS,
            share_params=True, centralized=True, frames=2, recurrent=True,
        )  # fmt: skip
    with pytest.raises(ValueError, match="frames must be a positive divisor of in_channels=6"):
        MultiAgentQNet(
            n_agents=2, in_channels=6, view_size=SIDE, n_features=FEATURES, n_actions=ACTIONS,
            share_params=True, centralized=False, frames=4, recurrent=True,
        )  # fmt: skip
