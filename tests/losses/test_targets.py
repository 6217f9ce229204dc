"""The losses by hand: DQN / double-DQN / MAPF-DQN targets, the averaged target, importance
weights and masks."""

import dataclasses

import pytest
import torch
from phalanx.collectors import make_collector

from phalanx.algorithms import ALGOS, decentralized_actor

TINY = {"hidden_sizes": [8], "channels": [4], "learning_starts": 1, "lr": 1e-2}


def tiny_learner(name, env, seed=0, buffer=None, **overrides):
    config = ALGOS[name](**{**TINY, **overrides})
    config.buffer = dataclasses.replace(
        config.buffer, capacity=500, batch_size=16, **(buffer or {})
    )
    return config.build(env=env, group="team0", seed=seed)


def fill(learner, env, frames=64):
    collector = make_collector(
        env=env, policy=learner.policy(explore=True), frames_per_batch=frames, total_frames=frames
    )
    for batch in collector:
        learner.extend(batch)
    collector.shutdown()


def perturb_target(learner):
    generator = torch.Generator().manual_seed(3)
    for value in learner.loss.target_value_network_params.values(True, True):
        value.data.add_(torch.randn(value.shape, generator=generator) * 0.5)


def target_q(learner, observation, features):
    with learner.loss.target_value_network_params.to_module(learner.loss.value_network):
        return learner.net(observation, features)


@pytest.mark.parametrize("name", ["dqn", "ddqn", "mapf_dqn"])
def test_td_error_matches_hand_computed_target(name, corridor_env):
    learner = tiny_learner(name, corridor_env, gamma=0.8)
    fill(learner, corridor_env)
    perturb_target(learner)
    sample = learner._sample()
    terminated = sample["next", "terminated"].clone()
    terminated.view(-1)[::3] = True
    sample.set(("next", "terminated"), terminated)
    learner.loss(sample)
    with torch.no_grad():
        q = learner.net(sample["observation"], sample["features"])
        chosen = q.gather(-1, sample["action"].unsqueeze(-1)).squeeze(-1)
        next_obs, next_feat = sample["next", "observation"], sample["next", "features"]
        next_target = target_q(learner, next_obs, next_feat)
        if learner.loss.double_dqn:
            best = learner.net(next_obs, next_feat).argmax(-1, keepdim=True)
            bootstrap = next_target.gather(-1, best).squeeze(-1)
        else:
            bootstrap = next_target.max(-1).values
        alive = 1.0 - sample["next", "terminated"].squeeze(-1).float()
        target = sample["next", "reward"].squeeze(-1) + 0.8 * alive * bootstrap
    torch.testing.assert_close(sample["td_error"].squeeze(-1), (chosen - target).pow(2))


def test_double_and_plain_targets_differ(corridor_env):
    errors = {}
    for name in ("dqn", "ddqn"):
        learner = tiny_learner(name, corridor_env)
        fill(learner, corridor_env)
        perturb_target(learner)
        torch.manual_seed(0)
        sample = learner._sample()
        learner.loss(sample)
        errors[name] = sample["td_error"]
    assert not torch.allclose(errors["dqn"], errors["ddqn"])


def test_averaged_target_is_the_mean_of_agent_params(corridor_env):
    learner = tiny_learner("mapf_dqn", corridor_env, target_update_interval=3)
    online = learner.loss.value_network_params
    target = learner.loss.target_value_network_params

    def mean_of_agents():
        return online.data.apply(lambda p: p.mean(0, keepdim=True).expand_as(p))

    assert (target.data == mean_of_agents()).all()
    fill(learner, corridor_env)
    for _ in range(3):
        learner._optimizer_step()
    refreshed = mean_of_agents().clone()
    assert (target.data == refreshed).all()
    weight = target.data.get(("module", "0", "module", "params", "body", "0", "kernel"))
    assert torch.equal(weight[0], weight[1])
    learner._optimizer_step()
    assert (target.data == refreshed).all()
    assert not (target.data == mean_of_agents()).all()


def test_per_agent_minibatches_are_independent(corridor_env):
    learner = tiny_learner("mapf_dqn", corridor_env)
    fill(learner, corridor_env)
    sample = learner._sample()
    assert sample.batch_size == (16, 2)
    assert not torch.equal(sample["index"][:, 0], sample["index"][:, 1])


@pytest.mark.parametrize("name", ["dqn", "mapf_dqn"])
def test_importance_weights_reach_agent_loss(name, corridor_env):
    learner = tiny_learner(name, corridor_env, buffer={"kind": "prioritized"})
    fill(learner, corridor_env)
    sample = learner._sample()
    sample.set("priority_weight", torch.ones(sample.shape))
    unweighted = learner.loss(sample)["loss"]
    weight = torch.rand(sample.shape, generator=torch.Generator().manual_seed(0))
    sample.set("priority_weight", weight)
    weighted = learner.loss(sample)["loss"]
    expected = (learner_elementwise(learner, sample) * weight).sum() / weight.sum()
    assert not torch.allclose(weighted, unweighted)
    torch.testing.assert_close(weighted, expected)


def learner_elementwise(learner, sample):
    reduction = learner.loss.reduction
    learner.loss.reduction = "none"
    stripped = sample.exclude("priority_weight")
    per_item = learner.loss(stripped)["loss"]
    learner.loss.reduction = reduction
    return per_item


def test_importance_weights_reach_joint_loss(corridor_env):
    learner = tiny_learner("ctdt", corridor_env)
    fill(learner, corridor_env)
    sample = learner._sample()
    mask = sample["team0", "mask"]
    sample.set("group_priority_weight", torch.ones(mask.shape))
    unweighted = learner.loss(sample)["loss"]
    sample.set(
        "group_priority_weight", torch.linspace(0.1, 1.0, mask.shape[0])[:, None].expand_as(mask)
    )
    assert not torch.allclose(learner.loss(sample)["loss"], unweighted)


def test_beta_changes_the_update_once_priorities_differ(make_corridor):
    losses = {}
    for beta in (0.0, 1.0):
        env = make_corridor(seed=0)
        torch.manual_seed(0)
        learner = tiny_learner(
            "ctdt", env, buffer={"kind": "prioritized", "beta": beta, "beta_frames": 10**9}
        )
        fill(learner, env)
        size = len(learner.buffer)
        priority = torch.rand(size, generator=torch.Generator().manual_seed(0)) + 0.01
        learner.buffer.update_priority(torch.arange(size), priority)
        losses[beta] = learner._optimizer_step()["train/td_loss"]
    assert losses[0.0] != pytest.approx(losses[1.0])


def test_masked_agents_contribute_nothing(corridor_env):
    learner = tiny_learner("ctdt", corridor_env, buffer={"kind": "uniform"})
    fill(learner, corridor_env)
    sample = learner._sample()
    mask = sample["team0", "mask"].clone()
    mask[:, 1] = False
    sample.set(("team0", "mask"), mask)

    def loss_and_grads(td):
        learner.optimizer.zero_grad()
        loss = learner.loss(td)["loss"]
        loss.backward()
        return loss.detach(), [p.grad.clone() for p in learner.loss.parameters()]

    loss, grads = loss_and_grads(sample.clone())
    poisoned = sample.clone()
    poisoned.set(("next", "team0", "reward"), poisoned["next", "team0", "reward"].clone())
    poisoned["next", "team0", "reward"][:, 1] = 1e6
    poisoned["team0", "action"][:, 1] = (poisoned["team0", "action"][:, 1] + 1) % 5
    poisoned_loss, poisoned_grads = loss_and_grads(poisoned)
    torch.testing.assert_close(poisoned_loss, loss)
    for grad, other in zip(grads, poisoned_grads, strict=True):
        torch.testing.assert_close(grad, other)
    mask[:, 1] = True
    poisoned.set(("team0", "mask"), mask)
    assert loss_and_grads(poisoned)[0] > 1e3 * loss


def test_ctdt_decentralized_actor_runs_on_a_larger_team(make_corridor):
    env = make_corridor(num_envs=2, n_agents=2)
    learner = tiny_learner("ctdt", env)
    fill(learner, env)
    big = make_corridor(num_envs=3, n_agents=5)
    actor = ALGOS["ctdt"](finetune_steps=5).test_phase(learner, env=big)
    td = actor(big.reset())
    assert td["team0", "action"].shape == (3, 5)
    assert td["team0", "action_value"].shape == (3, 5, 5)
    with pytest.raises(ValueError, match="joint"):
        decentralized_actor(tiny_learner("dqn", env), env=big)


def test_hard_update_copies_online_every_tau_steps(corridor_env):
    learner = tiny_learner("ddqn", corridor_env, target_update_interval=3)
    online = learner.loss.value_network_params.data
    target = learner.loss.target_value_network_params.data
    fill(learner, corridor_env)
    for step in range(1, 7):
        learner._optimizer_step()
        assert (target == online).all() == (step % 3 == 0)


def test_bad_learner_settings_are_clear_errors(corridor_env):
    with pytest.raises(ValueError, match="'tensorized'"):
        tiny_learner("dqn", corridor_env, mode="tensorized")
    with pytest.raises(ValueError, match="'rnn'"):
        tiny_learner("ddqn", corridor_env, trunk="rnn")
    with pytest.raises(ValueError, match="'team9'"):
        ALGOS["dqn"]().build(env=corridor_env, group="team9")
