"""The stateful GRU Q-network: acting carries the state, episode starts reset it, a replayed
sequence reproduces the acting-time values, and the bootstrap reads each step's next view."""

import pytest
import torch
from phalanx.modules import StatefulMultiAgentQNet, StatefulQModule
from phalanx.modules.recurrent import STATE_KEY, with_context
from tensordict import TensorDict

CHANNELS, SIDE, FEATURES, ACTIONS, HIDDEN = 2, 3, 2, 4, 6


def make_net(n_agents=2, share_params=True, trunk="mlp"):
    torch.manual_seed(0)
    return StatefulMultiAgentQNet(
        n_agents=n_agents,
        in_channels=CHANNELS,
        view_size=SIDE,
        n_features=FEATURES,
        n_actions=ACTIONS,
        share_params=share_params,
        trunk=trunk,
        hidden_sizes=(HIDDEN, 5),
        channels=(3,),
    )


def episode(steps, n_agents, batch=2):
    """Random views and features of ``steps`` env steps: ``[steps, batch, n, ...]``."""
    generator = torch.Generator().manual_seed(1)
    views = torch.randint(0, 2, (steps, batch, n_agents, CHANNELS, SIDE, SIDE), generator=generator)
    features = torch.randn(steps, batch, n_agents, FEATURES, generator=generator)
    return views.to(torch.uint8), features


def act(module, view, features, state=None, is_init=None):
    batch = view.shape[0]
    group = {"observation": view, "features": features}
    if state is not None:
        group[STATE_KEY] = state
    td = TensorDict({"team0": group}, batch_size=[batch])
    if is_init is not None:
        td.set("is_init", is_init.view(batch, 1))
    module(td)
    return td.get(("team0", "action_value")), td.get(("next", "team0", STATE_KEY))


@pytest.mark.parametrize("share_params", [True, False])
def test_acting_carries_the_state_and_an_episode_start_resets_it(share_params):
    net = make_net(share_params=share_params)
    module = StatefulQModule(net, group="team0")
    views, features = episode(3, 2)
    q0, state = act(module, views[0], features[0])
    assert state.shape == (2, 2, HIDDEN)
    q1, state1 = act(module, views[1], features[1], state)
    q1_fresh, _ = act(module, views[1], features[1])
    assert not torch.allclose(q1, q1_fresh)
    # is_init on sub-env 1 only: its agents restart from zeros, sub-env 0 keeps its state
    q_reset, _ = act(module, views[1], features[1], state, torch.tensor([False, True]))
    torch.testing.assert_close(q_reset[0], q1[0])
    torch.testing.assert_close(q_reset[1], q1_fresh[1])


def stored_sequence(views, features, states, start, length, agent):
    """One agent's replayed sequence (sub-env 0), as agent_sequences stores it, ``[1, L]``."""
    window = slice(start, start + length)
    steps = TensorDict(
        {
            "observation": views[window, 0, agent].unsqueeze(0),
            "features": features[window, 0, agent].unsqueeze(0),
            "is_init": torch.zeros(1, length, dtype=torch.bool),
            STATE_KEY: states[start][0, agent].expand(1, length, HIDDEN),
            "next": {
                "observation": views[start + 1 : start + length + 1, 0, agent].unsqueeze(0),
                "features": features[start + 1 : start + length + 1, 0, agent].unsqueeze(0),
            },
        },
        batch_size=[1, length],
    )
    return with_context(steps)


def acted_episode(module, views, features):
    """States before each step and Q-values of each step, acting from a zero state."""
    states, q_values, state = [], [], torch.zeros(views.shape[1], views.shape[2], HIDDEN)
    for step in range(views.shape[0]):
        states.append(state)
        q, state = act(module, views[step], features[step], state)
        q_values.append(q)
    return states, q_values


def acted_and_stored():
    """A shared net's module, its acting-time Q-values over 6 steps and agent 1's stored
    sequence of steps 1-4."""
    module = StatefulQModule(make_net(share_params=True), group="team0")
    views, features = episode(6, 2)
    states, q_values = acted_episode(module, views, features)
    return module, q_values, stored_sequence(views, features, states, start=1, length=4, agent=1)


def test_a_replayed_sequence_reproduces_the_acting_values_and_bootstraps_on_next_views():
    module, q_values, sequence = acted_and_stored()
    replayed = module(sequence.clone(False)).get("action_value")
    expected = torch.stack([q_values[t][0, 1] for t in range(1, 5)]).unsqueeze(0)
    torch.testing.assert_close(replayed, expected)
    # the next entries: step t's next view from the state after step t (= acting at t + 1)
    bootstrap = module(sequence.get("next").clone(False)).get("action_value")
    expected_next = torch.stack([q_values[t][0, 1] for t in range(2, 6)]).unsqueeze(0)
    torch.testing.assert_close(bootstrap, expected_next)


def test_an_n_step_window_bootstraps_from_its_last_steps_next_view_and_state():
    module, q_values, sequence = acted_and_stored()
    # windows of 2, 2, 2, 1 steps: step t's next view is that after step t + K - 1
    steps = torch.tensor([2, 2, 2, 1]).view(1, 4, 1)
    last = [2, 3, 4, 4]
    following = sequence.get("next")
    for key in ("observation", "features"):
        following.set(key, following.get(key)[:, [t - 1 for t in last]])
    sequence.set("steps_to_next_obs", steps)
    sequence = with_context(sequence)
    bootstrap = module(sequence.get("next").clone(False)).get("action_value")
    expected = torch.stack([q_values[t + 1][0, 1] for t in last]).unsqueeze(0)
    torch.testing.assert_close(bootstrap, expected)


def test_per_agent_sequences_use_agent_i_network_and_burn_in_stops_the_gradient():
    net = make_net(n_agents=2, share_params=False)
    for value in net.params.values(True, True):  # the two agents' nets differ
        value.data[1].add_(0.3)
    module = StatefulQModule(net, group="team0", burn_in=2)
    views, features = episode(5, 2)
    states, q_values = acted_episode(module, views, features)
    sequences = [stored_sequence(views, features, states, 0, 4, agent) for agent in (0, 1)]
    sample = torch.stack(sequences, 1)  # [1, n_agents, L]: column i trains network i
    replayed = module(sample.clone(False)).get("action_value")
    for agent in (0, 1):
        expected = torch.stack([q_values[t][0, agent] for t in range(4)])
        torch.testing.assert_close(replayed[0, agent], expected)
    # burn-in: no gradient reaches the stored state through the first two steps
    for burn_in, reaches in ((2, False), (0, True)):
        module.burn_in = burn_in
        start = sample.get(STATE_KEY).clone().requires_grad_(True)
        probe = sample.clone(False)
        probe.set(STATE_KEY, start)
        module(probe).get("action_value")[:, :, 2:].sum().backward()
        assert (start.grad is not None and bool(start.grad.any())) is reaches


def test_the_primer_declares_a_zero_state_per_agent():
    module = StatefulQModule(make_net(n_agents=3), group="team0")
    spec = module.make_tensordict_primer().primers
    assert spec["team0", STATE_KEY].shape == (3, HIDDEN)


def test_cnn_trunk_and_refused_arguments():
    net = make_net(trunk="cnn")
    assert any(isinstance(layer, torch.nn.Conv2d) for layer in net._empty_net.modules())
    with pytest.raises(ValueError, match="fixes"):
        StatefulMultiAgentQNet(
            n_agents=2,
            in_channels=CHANNELS,
            view_size=SIDE,
            n_features=FEATURES,
            n_actions=ACTIONS,
            share_params=True,
            centralized=True,
        )
