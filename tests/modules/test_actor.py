"""The group actor: greedy actions are the argmax, epsilon draws random actions per agent."""

import pytest
import torch
from phalanx.envs.battle import BattleEnv
from phalanx.modules import MultiAgentQNet, RandomGroupPolicy, make_q_actor
from torchrl.envs.utils import ExplorationType, set_exploration_type


@pytest.fixture
def env():
    return BattleEnv(num_envs=4, height=8, width=8, n_per_team=3, view_radius=1, seed=0)


def net_for(env):
    return MultiAgentQNet(
        n_agents=3,
        in_channels=8,
        view_size=3,
        n_features=13,
        n_actions=7,
        share_params=True,
        centralized=False,
        hidden_sizes=(16,),
    )


def test_greedy_actor_writes_argmax_action(env):
    actor = make_q_actor(net=net_for(env), env=env, group="red")
    td = actor(env.reset())
    action, values = td["red", "action"], td["red", "action_value"]
    assert action.shape == (4, 3) and values.shape == (4, 3, 7)
    torch.testing.assert_close(action, values.argmax(-1))
    assert "action" not in td["blue"]


def test_epsilon_one_is_uniform_and_zero_is_greedy(env):
    net = net_for(env)
    td = env.reset().expand(500, 4).clone()
    greedy = make_q_actor(net=net, env=env, group="red")(td.clone())["red", "action"]
    random = make_q_actor(net=net, env=env, group="red", epsilon=1.0)(td.clone())["red", "action"]
    same = make_q_actor(net=net, env=env, group="red", epsilon=0.0)(td.clone())["red", "action"]
    assert torch.equal(same, greedy)
    counts = torch.bincount(random.flatten(), minlength=7).float() / random.numel()
    assert counts.min() > 0.12 and counts.max() < 0.17
    disagree = (random != greedy).float().mean()
    assert 0.8 < disagree < 0.9


def test_unknown_group_is_a_clear_error(env):
    with pytest.raises(ValueError, match="'green'"):
        make_q_actor(net=net_for(env), env=env, group="green")


def test_random_policy_covers_the_action_space(env):
    td = RandomGroupPolicy(env=env, group="blue")(env.reset().expand(100, 4).clone())
    assert td["blue", "action"].shape == (100, 4, 3)
    assert set(td["blue", "action"].unique().tolist()) == set(range(7))


def test_evaluation_epsilon_acts_under_deterministic_exploration(env):
    net = net_for(env)
    td = env.reset().expand(200, 4).clone()
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        greedy = make_q_actor(net=net, env=env, group="red")(td.clone())["red", "action"]
        plain = make_q_actor(net=net, env=env, group="red", epsilon=1.0)(td.clone())
        fixed = make_q_actor(net=net, env=env, group="red", epsilon=1.0, always_explore=True)(
            td.clone()
        )
    # torchrl's EGreedyModule is silent under DETERMINISTIC; the fixed one still explores.
    assert torch.equal(plain["red", "action"], greedy)
    changed = fixed["red", "action"].ne(greedy).float().mean()
    assert changed > 0.7  # uniform over 7 actions differs from the argmax 6/7 of the time
