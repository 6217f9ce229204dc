"""MADDPG's modules: straight-through Gumbel actions, per-agent/shared actors, the central
critic (every agent's value depends on every teammate), the gradient path actor -> critic, the
policy's greedy and sampled actions."""

import pytest
import torch
from phalanx.envs.formation import FormationEnv
from phalanx.modules import (
    CentralCritic,
    GumbelSoftmaxActor,
    make_gumbel_policy,
    straight_through_gumbel,
)
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

CHANNELS, SIDE, FEATURES, ACTIONS = 3, 3, 4, 5
DIMS = {"in_channels": CHANNELS, "view_size": SIDE, "n_features": FEATURES, "n_actions": ACTIONS}


def inputs(batch, n_agents):
    observation = torch.randint(0, 2, (batch, n_agents, CHANNELS, SIDE, SIDE), dtype=torch.uint8)
    return observation, torch.randn(batch, n_agents, FEATURES)


def make_actor(n_agents=3, share_params=False, **kwargs):
    return GumbelSoftmaxActor(
        n_agents=n_agents, share_params=share_params, hidden_sizes=(16,), **DIMS, **kwargs
    )


def make_critic(n_agents=3, trunk="cnn"):
    return CentralCritic(n_agents=n_agents, trunk=trunk, hidden_sizes=(16,), channels=(4,), **DIMS)


def is_one_hot(action: torch.Tensor) -> bool:
    return bool(((action == 0) | (action == 1)).all() and (action.sum(-1) == 1).all())


def test_straight_through_gumbel_is_one_hot_with_the_relaxed_gradient():
    torch.manual_seed(0)
    logits = torch.randn(64, ACTIONS, requires_grad=True)
    action = straight_through_gumbel(logits, temperature=0.5)
    assert is_one_hot(action.detach())
    weights = torch.randn(ACTIONS)
    (action * weights).sum().backward()
    assert logits.grad is not None and logits.grad.abs().sum() > 0
    # the relaxed softmax's gradient sums to zero over the actions of each row
    torch.testing.assert_close(logits.grad.sum(-1), torch.zeros(64), atol=1e-5, rtol=0)


def test_straight_through_samples_follow_the_softmax():
    torch.manual_seed(1)
    logits = torch.tensor([2.0, 0.0, -1.0, 0.5, -2.0])
    samples = straight_through_gumbel(logits.expand(20_000, ACTIONS))
    frequency = samples.mean(0)
    torch.testing.assert_close(frequency, logits.softmax(-1), atol=0.02, rtol=0)


@pytest.mark.parametrize("share_params", [False, True])
def test_actor_writes_one_hot_actions_for_any_team_size(share_params):
    torch.manual_seed(0)
    actor = make_actor(share_params=share_params)
    observation, features = inputs(2, 3)
    action = actor(observation, features)
    assert action.shape == (2, 3, ACTIONS) and is_one_hot(action)
    big_observation, big_features = inputs(2, 7)
    big_observation[:, 3:6], big_features[:, 3:6] = observation, features
    logits = actor.logits(big_observation, big_features)
    assert logits.shape == (2, 7, ACTIONS)
    # agents 3..5 use actors 0..2 (modulo) or the shared actor: same inputs, same logits
    torch.testing.assert_close(logits[:, 3:6], actor.logits(observation, features))


def test_critic_values_depend_on_every_teammates_action():
    torch.manual_seed(0)
    critic = make_critic()
    observation, features = inputs(4, 3)
    action = torch.nn.functional.one_hot(torch.zeros(4, 3, dtype=torch.long), ACTIONS).float()
    value = critic(observation, features, action)
    assert value.shape == (4, 3, 1)
    changed = action.clone()
    changed[:, 2] = torch.nn.functional.one_hot(torch.tensor(3), ACTIONS).float()
    other = critic(observation, features, changed)
    # agent 0's value moves when agent 2 acts otherwise: the critic is centralized
    assert (other[:, 0] - value[:, 0]).abs().max() > 1e-6


def test_critic_refuses_wrong_action_shapes():
    critic = make_critic()
    observation, features = inputs(2, 3)
    with pytest.raises(ValueError, match="one-hot actions"):
        critic(observation, features, torch.zeros(2, 3, dtype=torch.long))


@pytest.mark.parametrize("share_params", [False, True])
def test_actor_gradient_flows_through_the_critic(share_params):
    torch.manual_seed(0)
    actor, critic = make_actor(share_params=share_params), make_critic(trunk="mlp")
    observation, features = inputs(8, 3)
    value = critic(observation, features, actor(observation, features))
    (-value.mean()).backward()
    grads = [p.grad for p in actor.parameters()]
    assert all(g is not None for g in grads) and sum(float(g.abs().sum()) for g in grads) > 0
    if not share_params:
        # every agent's own actor gets a gradient (stacked per-agent parameters)
        first = next(actor.net.params.values(True, True)).grad
        assert (first.flatten(1).abs().sum(-1) > 0).all()


def test_gumbel_policy_is_greedy_or_sampled():
    torch.manual_seed(0)
    env = FormationEnv(num_envs=64, height=6, width=6, n_agents=3, view_radius=1, max_steps=5)
    dims = {"in_channels": env.observation_spec["team0", "observation"].shape[-3]}
    actor = GumbelSoftmaxActor(
        n_agents=3,
        share_params=False,
        view_size=3,
        n_features=env.observation_spec["team0", "features"].shape[-1],
        n_actions=5,
        hidden_sizes=(16,),
        **dims,
    )
    td = env.reset()
    greedy = make_gumbel_policy(actor=actor, env=env, group="team0", explore=False)(td.clone())
    logits = greedy.get(("team0", "action_value"))
    assert torch.equal(greedy.get(("team0", "action")), logits.argmax(-1))
    explore = make_gumbel_policy(actor=actor, env=env, group="team0", explore=True, epsilon=0.0)
    sampled = explore(td.clone()).get(("team0", "action"))
    assert sampled.shape == (64, 3) and not torch.equal(sampled, logits.argmax(-1))
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        assert torch.equal(explore(td.clone()).get(("team0", "action")), logits.argmax(-1))
    always_random = make_gumbel_policy(
        actor=actor, env=env, group="team0", explore=True, epsilon=1.0
    )
    bigger = TensorDict(
        {"team0": {"observation": td["team0", "observation"][:, [0, 1, 2, 0]]}}, batch_size=[64]
    )
    bigger["team0", "features"] = td["team0", "features"][:, [0, 1, 2, 0]]
    random_action = always_random(bigger).get(("team0", "action"))
    assert random_action.shape == (64, 4)
    # uniform over 5 actions: about one in five matches the greedy action
    greedy_big = bigger.get(("team0", "action_value")).argmax(-1)
    assert 0.1 < float((random_action == greedy_big).float().mean()) < 0.35


def test_evaluation_epsilon_acts_under_deterministic_exploration():
    torch.manual_seed(0)
    env = FormationEnv(num_envs=200, height=6, width=6, n_agents=3, view_radius=1, max_steps=5)
    actor = GumbelSoftmaxActor(
        n_agents=3,
        share_params=True,
        in_channels=env.observation_spec["team0", "observation"].shape[-3],
        view_size=3,
        n_features=env.observation_spec["team0", "features"].shape[-1],
        n_actions=5,
        hidden_sizes=(16,),
    )
    td = env.reset()
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        greedy = make_gumbel_policy(actor=actor, env=env, group="team0", explore=False)
        noisy = make_gumbel_policy(actor=actor, env=env, group="team0", explore=False, epsilon=1.0)
        argmax = greedy(td.clone()).get(("team0", "action"))
        action = noisy(td.clone()).get(("team0", "action"))
    # uniform over 5 actions differs from the argmax 4/5 of the time
    assert 0.7 < float(action.ne(argmax).float().mean()) < 0.9


def test_pooled_critic_serves_any_team_size_and_reads_the_teammates():
    from phalanx.modules.maddpg import PooledCritic

    critic = PooledCritic(
        in_channels=3, view_size=3, n_features=4, n_actions=5, hidden_sizes=[8], trunk="mlp"
    )
    for n in (2, 7):
        observation = torch.randint(0, 2, (4, n, 3, 3, 3), dtype=torch.uint8)
        features = torch.randn(4, n, 4)
        action = torch.nn.functional.one_hot(torch.randint(0, 5, (4, n)), 5)
        value = critic(observation, features, action)
        assert value.shape == (4, n, 1)
    changed = action.clone()
    changed[:, -1] = torch.roll(action[:, -1], 1, -1)
    # agent 0's value moves when only the last teammate's action changes: it is centralized
    assert not torch.allclose(value[:, 0], critic(observation, features, changed)[:, 0])


@pytest.mark.parametrize("share_params", [False, True])
def test_stateful_actors_replay_a_team_sequence_as_they_acted_and_bootstrap_on_next_views(
    share_params,
):
    from phalanx.modules.maddpg import SequenceActor, with_team_context
    from phalanx.modules.recurrent import STATE_KEY, StatefulQModule
    from torchrl.envs.utils import step_mdp

    torch.manual_seed(0)
    batch, length, n_agents = 2, 4, 3
    actor = make_actor(n_agents, share_params, stateful=True)
    acting = StatefulQModule(actor.net, group="team0")
    views = [inputs(batch, n_agents) for _ in range(length + 1)]
    is_init = torch.zeros(batch, length, dtype=torch.bool)
    is_init[1, 2] = True  # sub-env 1 starts an episode at step 2: its state restarts there
    start = torch.randn(batch, n_agents, actor.net.hidden)
    # acting, step by step, from the stored start state
    state, acted, after = start, [], []
    for step in range(length + 1):
        observation, features = views[step]
        td = TensorDict(
            {"team0": {"observation": observation, "features": features, STATE_KEY: state}},
            batch_size=[batch],
        )
        if step < length:
            td.set("is_init", is_init[:, step : step + 1])
        acting(td)
        acted.append(td["team0", "action_value"])
        state = td["next", "team0", STATE_KEY]
        after.append(state)
    sequence = TensorDict(
        {
            "team0": {
                "observation": torch.stack([v[0] for v in views[:length]], 1),
                "features": torch.stack([v[1] for v in views[:length]], 1),
            },
            "is_init": is_init,
            STATE_KEY: start.unsqueeze(1).expand(batch, length, n_agents, -1),
            "next": {
                "team0": {
                    "observation": torch.stack([v[0] for v in views[1:]], 1),
                    "features": torch.stack([v[1] for v in views[1:]], 1),
                }
            },
        },
        batch_size=[batch, length],
    )
    module = SequenceActor(actor, group="team0", burn_in=1)
    torch.testing.assert_close(module.logits(sequence), torch.stack(acted[:length], 1))
    # the target reads step t's next view from the state after step t (no reset: an episode
    # that starts at t + 1 is a separate transition, whose own step resets)
    following = step_mdp(with_team_context(sequence, "team0"), keep_other=False)
    torch.manual_seed(1)
    module(following)
    torch.manual_seed(1)
    expected = []
    for step in range(length):
        observation, features = views[step + 1]
        td = TensorDict(
            {"team0": {"observation": observation, "features": features, STATE_KEY: after[step]}},
            batch_size=[batch],
        )
        expected.append(acting(td)["team0", "action_value"])
    expected = straight_through_gumbel(torch.stack(expected, 1), actor.temperature)
    torch.testing.assert_close(following["team0", "action_onehot"], expected)


def test_sequence_actor_needs_a_stateful_actor_and_its_burn_in_has_no_gradient():
    from phalanx.modules.maddpg import SequenceActor

    with pytest.raises(ValueError, match="needs a stateful GumbelSoftmaxActor"):
        SequenceActor(make_actor(), group="team0")
    actor = make_actor(stateful=True)
    observation, features = inputs(2, 3)
    view = observation.unsqueeze(1).expand(2, 3, 3, CHANNELS, SIDE, SIDE)
    state = torch.zeros(2, 3, actor.net.hidden)
    is_init = torch.zeros(2, 3, dtype=torch.bool)
    logits, states = actor.sequence_logits(
        view, features.unsqueeze(1).expand(2, 3, 3, -1), state, is_init, burn_in=2
    )
    assert logits.shape == (2, 3, 3, ACTIONS) and states.shape == (2, 3, 3, actor.net.hidden)
    # the burn-in steps' logits reach the head, not the GRU
    logits[:, :2].sum().backward(retain_graph=True)
    gru = [p for name, p in actor.net.params.items(True, True) if "gru" in str(name)]
    assert gru and all(p.grad is None or not p.grad.any() for p in gru)
    logits[:, 2].sum().backward()
    assert any(p.grad is not None and p.grad.any() for p in gru)


def test_pooled_heads_critic_selects_its_own_actions_value_and_reads_the_teammates():
    from phalanx.modules.maddpg import PooledHeadsCritic

    torch.manual_seed(0)
    critic = PooledHeadsCritic(
        in_channels=3, view_size=3, n_features=4, n_actions=5, hidden_sizes=[8], trunk="mlp"
    )
    for n in (1, 2, 6):
        observation = torch.randint(0, 2, (4, n, 3, 3, 3), dtype=torch.uint8)
        features = torch.randn(4, n, 4)
        action = torch.nn.functional.one_hot(torch.randint(0, 5, (4, n)), 5)
        values = critic.action_values(observation, features, action)
        assert values.shape == (4, n, 5)
        value = critic(observation, features, action)
        assert value.shape == (4, n, 1)
        chosen = values.gather(-1, action.argmax(-1, keepdim=True))
        torch.testing.assert_close(value, chosen)
    # agent 0's own action only selects an entry of its values: they do not move with it
    other = action.clone()
    other[:, 0] = torch.roll(action[:, 0], 1, -1)
    torch.testing.assert_close(
        critic.action_values(observation, features, other)[:, 0], values[:, 0]
    )
    # a teammate's action moves agent 0's values: the critic is centralized
    changed = action.clone()
    changed[:, -1] = torch.roll(action[:, -1], 1, -1)
    assert not torch.allclose(
        critic.action_values(observation, features, changed)[:, 0], values[:, 0]
    )
    with pytest.raises(ValueError, match="one-hot actions"):
        critic(observation, features, action[..., :4])
