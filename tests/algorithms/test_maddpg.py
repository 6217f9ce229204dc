"""Discrete MADDPG: the DDPGLoss wiring (the actor loss trains only the actors, the value loss
only the critic), exact resume with shared actors and a prioritized memory, training through
``phalanx train`` on tiny formation and battle envs, evaluation on more agents than trained."""

import dataclasses
import io

import pytest
import torch
from phalanx.collectors import make_collector
from phalanx.envs.formation import FormationEnv
from phalanx.modules.qnet import GRUCell
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from phalanx.algorithms import ALGOS, MADDPGConfig, MADDPGLearner
from phalanx.config import compose
from phalanx.evaluation import evaluate_run
from phalanx.outputs import read_metrics
from phalanx.train import train

COMMON = [
    "algo=maddpg",
    "collector.num_envs=2",
    "eval.episodes=2",
    "eval.final_episodes=2",
    "eval.every=1",
    "eval.gif=false",
    "train.progress=false",
    "device=cpu",
    "threads=1",
    "algo.learning_starts=4",
    "algo.updates_per_batch=2",
    "algo.buffer.capacity=500",
    "algo.buffer.batch_size=8",
    "algo.hidden_sizes=[16]",
    "algo.channels=[4]",
    "algo.critic_warmup=0",
]
#: two iterations on a 7x7 grid with 3 agents; the evaluation env has 5 agents on 9x9.
FORMATION = [
    "env=formation",
    "env.height=7",
    "env.width=7",
    "env.n_landmarks=3",
    "env.view_radius=1",
    "env.max_steps=8",
    "train.total_frames=32",
    "+eval.env={height: 9, width: 9, n_landmarks: 5}",
    *COMMON,
]
BATTLE = [
    "env=battle",
    "env.height=8",
    "env.width=8",
    "env.n_per_team=2",
    "env.view_radius=1",
    "env.max_steps=8",
    "train.total_frames=32",
    "algo.share_actor_params=true",
    *COMMON,
]


def tiny_env(num_envs=2, n_agents=3):
    return FormationEnv(
        num_envs=num_envs, height=6, width=6, n_agents=n_agents, view_radius=1, max_steps=6, seed=0
    )


def tiny_learner(env, seed=0, kind="uniform", **overrides) -> MADDPGLearner:
    config = dataclasses.replace(
        MADDPGConfig(hidden_sizes=[8], channels=[4], learning_starts=1), **overrides
    )
    config.buffer = dataclasses.replace(config.buffer, kind=kind, capacity=256, batch_size=8)
    return config.build(env=env, group="team0", seed=seed)


def collect(learner, env, iterations, start=0):
    collector = make_collector(
        env=env,
        policy=learner.policy(explore=True),
        frames_per_batch=8,
        total_frames=8 * iterations,
    )
    metrics = []
    for index, batch in enumerate(collector):
        learner.extend(batch)
        metrics.append(learner.update(start + 8 * (index + 1)))
    collector.shutdown()
    return metrics


def grads(parameters):
    return sum(float(p.grad.abs().sum()) for p in parameters if p.grad is not None)


def test_actor_loss_trains_the_actors_and_value_loss_the_critic():
    env = tiny_env()
    learner = tiny_learner(env)
    collect(learner, env, iterations=1)
    actor_params = list(learner.loss.actor_network_params.values(True, True))
    critic_params = list(learner.loss.value_network_params.values(True, True))
    for name, trained, untouched in (
        ("loss_actor", actor_params, critic_params),
        ("loss_value", critic_params, actor_params),
    ):
        learner.optimizer.zero_grad(set_to_none=True)
        learner.loss(learner._minibatch())[name].backward()
        assert grads(trained) > 0 and grads(untouched) == 0, name
    # the policy acts with the parameters the optimizer changes
    assert {id(p) for p in learner.actor.parameters()} == {id(p) for p in actor_params}


def test_soft_targets_move_by_tau():
    env = tiny_env()
    learner = tiny_learner(env, tau=0.25)
    online = learner.loss.value_network_params.clone().detach()
    target = learner.loss.target_value_network_params.clone().detach()
    assert (online == target).all()
    collect(learner, env, iterations=1)
    online = learner.loss.value_network_params.detach()
    expected = target.apply(lambda t, o: 0.75 * t + 0.25 * o, online)
    torch.testing.assert_close(learner.loss.target_value_network_params.detach(), expected)


@pytest.mark.parametrize(
    "share_actor_params,kind,sequences",
    [(True, "prioritized", False), (False, "uniform", False), (False, "prioritized", True)],
    ids=["shared-prioritized", "per-agent-uniform", "stateful-sequences"],
)
def test_state_dict_round_trip_gives_identical_outputs(share_actor_params, kind, sequences):
    options = {"recurrent": True, "sequence_length": 2, "burn_in": 1} if sequences else {}
    options.update(kind=kind, share_actor_params=share_actor_params)
    env = tiny_env()
    learner = tiny_learner(env, **options)
    collect(learner, env, iterations=2)
    blob = io.BytesIO()
    torch.save(learner.state_dict(), blob)
    blob.seek(0)
    resumed = tiny_learner(tiny_env(), seed=9, **options)
    resumed.load_state_dict(torch.load(blob, weights_only=False))
    probe = tiny_env(n_agents=5).reset()
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        expected = learner.policy(explore=False)(probe.clone())
        got = resumed.policy(explore=False)(probe.clone())
    torch.testing.assert_close(expected["team0", "action_value"], got["team0", "action_value"])
    torch.manual_seed(3)
    after = collect(learner, tiny_env(), iterations=1, start=16)
    torch.manual_seed(3)
    assert collect(resumed, tiny_env(), iterations=1, start=16) == after
    assert after[-1]["train/updates"] == 3


def test_maddpg_learns_each_agents_rewarded_action_in_a_one_step_game():
    """Agent ``i`` gets +1 for action ``i + 1`` and ends: each per-agent actor must learn its own
    action through its own ``Q_i`` (the DDPGLoss signs, targets and gradient path)."""
    torch.manual_seed(0)
    env = tiny_env(num_envs=64)
    learner = tiny_learner(
        env, updates_per_batch=120, actor_lr=1e-2, critic_lr=1e-2, tau=0.1, hidden_sizes=[16]
    )
    team = env.reset().get("team0")
    action = torch.randint(0, 5, (64, 3))
    rewarded = torch.arange(1, 4)
    end = torch.ones(64, 3, 1, dtype=torch.bool)
    views = {"observation": team.get("observation"), "features": team.get("features")}
    mask = torch.ones(64, 3, dtype=torch.bool)
    reward = (action == rewarded).float()[..., None]
    learner.buffer.extend(
        TensorDict(
            {
                "team0": {**views, "action": action, "mask": mask},
                "next": {"team0": {**views, "reward": reward, "done": end, "terminated": end}},
            },
            batch_size=[64],
        )
    )
    probe = env.reset()
    before = learner.policy(explore=False)(probe.clone()).get(("team0", "action"))
    metrics = learner.update(10**6)
    after = learner.policy(explore=False)(probe.clone()).get(("team0", "action"))
    assert float((before == rewarded).float().mean()) < 0.6
    assert torch.equal(after, rewarded.expand_as(after))
    assert metrics["train/q_mean"] > 0 and metrics["train/actor_loss"] < -0.5


@pytest.mark.parametrize(
    "critic, share",
    [("joint", False), ("pooled", True), ("pooled_heads", True)],
    ids=["joint-per-agent", "pooled-shared", "pooled-heads-shared"],
)
def test_maddpg_climbs_a_cooperative_matrix_game_to_its_best_joint_action(critic, share):
    """A one-step cooperative matrix game: every agent gets the team's reward, the share of
    agents taking the target action plus 1 when all of them do (the target: the action the
    untrained actors take least). The stored actions are uniform, so the
    critic must tell each agent's part in the shared reward; each actor's gradient through its
    own Q_i must point at the target (the joint optimum), with the joint critic and per-agent
    actors as with the pooled critic and one shared actor."""
    torch.manual_seed(1)
    env = tiny_env(num_envs=128)
    learner = tiny_learner(
        env,
        critic=critic,
        critic_trunk="mlp",
        share_actor_params=share,
        updates_per_batch=150,
        actor_lr=1e-2,
        critic_lr=1e-2,
        tau=0.1,
        hidden_sizes=[32],
    )
    probe = env.reset()
    before = learner.policy(explore=False)(probe.clone()).get(("team0", "action"))
    target = int(torch.bincount(before.flatten(), minlength=5).argmin())  # not the untrained one
    team = probe.get("team0")
    action = torch.randint(0, 5, (128, 3))
    chose = (action == target).float()
    reward = (chose.mean(-1, keepdim=True) + chose.prod(-1, keepdim=True)).expand(128, 3)
    end = torch.ones(128, 3, 1, dtype=torch.bool)
    views = {"observation": team.get("observation"), "features": team.get("features")}
    mask = torch.ones(128, 3, dtype=torch.bool)
    learner.buffer.extend(
        TensorDict(
            {
                "team0": {**views, "action": action, "mask": mask},
                "next": {
                    "team0": {**views, "reward": reward[..., None], "done": end, "terminated": end}
                },
            },
            batch_size=[128],
        )
    )
    learner.update(10**6)
    after = learner.policy(explore=False)(probe.clone()).get(("team0", "action"))
    assert float(before.eq(target).float().mean()) < 0.2
    assert float(after.eq(target).float().mean()) > 0.95
    with torch.no_grad():
        one_hot = torch.nn.functional.one_hot(torch.full((128, 3), target), 5).float()
        best = learner.critic(views["observation"], views["features"], one_hot).mean()
        stored = torch.nn.functional.one_hot(action, 5).float()
        typical = learner.critic(views["observation"], views["features"], stored).mean()
    assert float(best) > float(typical) + 0.5  # the critic values the joint optimum


def test_bad_values_stop_with_one_clear_error():
    env = tiny_env()
    with pytest.raises(ValueError, match="critic_trunk"):
        tiny_learner(env, critic_trunk="rnn")
    with pytest.raises(ValueError, match="tau"):
        tiny_learner(env, tau=0.0)
    with pytest.raises(ValueError, match="temperature"):
        tiny_learner(env, temperature=0.0)


@pytest.mark.parametrize("overrides", [FORMATION, BATTLE], ids=["formation", "battle"])
def test_maddpg_trains_and_evaluates_on_more_agents(tmp_path, overrides):
    assert isinstance(ALGOS["maddpg"](), MADDPGConfig)
    summary = train(compose(overrides), tmp_path)
    rows = read_metrics(tmp_path / "metrics.csv")
    assert [row["iteration"] for row in rows] == [1, 2]
    formation = "env=formation" in overrides
    for prefix in ("train/",) if formation else ("train/red/", "train/blue/"):
        assert rows[-1][f"{prefix}updates"] == 4 and rows[-1][f"{prefix}td_loss"] >= 0
        assert f"{prefix}actor_loss" in rows[-1] and rows[-1][f"{prefix}actor_grad_norm"] >= 0
    assert summary["algo"] == "maddpg" and summary["frames"] == 32
    if formation:
        assert 0.0 <= summary["eval"]["coverage"] <= 1.0 and "eval/coverage" in rows[0]
        fields = evaluate_run(
            tmp_path, ["env.n_landmarks=9", "env.height=10", "env.width=10", "episodes=2"]
        )
        assert 0.0 <= fields["coverage"] <= 1.0 and 0 < fields["steps"] <= 8
    else:
        fields = evaluate_run(tmp_path, ["env.n_per_team=5", "env.height=10", "episodes=2"])
        assert 0.0 <= fields["alive_ratio"] <= 1.0 and 0 < fields["steps"] <= 8


@pytest.mark.parametrize("objective", ["own", "team"])
def test_the_learners_actor_objective_trains_only_the_actors(objective):
    env = tiny_env()
    learner = tiny_learner(env, actor_objective=objective)
    collect(learner, env, iterations=1)
    learner.optimizer.zero_grad(set_to_none=True)
    loss, logits = learner._actor_loss(learner._minibatch())
    loss.backward()
    assert logits.shape[-1] == 5
    assert grads(learner.actor.parameters()) > 0 and grads(learner.critic.parameters()) == 0


@pytest.mark.parametrize("objective, others_move", [("own", False), ("team", True)])
def test_own_objective_moves_an_actor_by_its_own_value_only(objective, others_move):
    """Per-agent actors, agent 0 acting in every row: under ``own`` only agent 0's actor gets a
    gradient (its own Q through its own action, the others' stored actions held)."""
    env = tiny_env()
    learner = tiny_learner(env, actor_objective=objective, share_actor_params=False)
    collect(learner, env, iterations=1)
    sample = learner._minibatch()
    mask = sample.get(("team0", "mask"))
    sample.set(("team0", "mask"), torch.ones_like(mask))
    learner._one_agent = lambda active: torch.zeros_like(active).index_fill_(-1, torch.tensor(0), 1)
    learner.optimizer.zero_grad(set_to_none=True)
    learner._actor_loss(sample)[0].backward()
    stacked = [p for p in learner.actor.parameters() if p.grad is not None and p.dim() > 1]
    assert stacked and all(p.grad[0].abs().sum() > 0 for p in stacked)
    others = sum(float(p.grad[1:].abs().sum()) for p in stacked)
    assert (others > 0) == others_move


def test_one_agent_per_row_acts_and_rows_without_active_agents_score_none():
    learner = tiny_learner(tiny_env())
    mask = torch.tensor([[True, False, True], [False, False, False], [False, True, False]])
    chosen = learner._one_agent(mask)
    assert chosen.sum(-1).tolist() == [1, 0, 1] and not (chosen & ~mask).any()


def test_critic_warmup_holds_the_actors_until_it_ends():
    env = tiny_env()
    learner = tiny_learner(env, critic_warmup=3, updates_per_batch=1)
    before = [p.detach().clone() for p in learner.actor.parameters()]
    metrics = collect(learner, env, iterations=3)
    assert metrics[-1]["train/updates"] == 3 and metrics[-1]["train/actor_updates"] == 0
    assert all(torch.equal(a, b) for a, b in zip(before, learner.actor.parameters(), strict=True))
    metrics = collect(learner, env, iterations=1, start=24)
    assert metrics[-1]["train/actor_updates"] == 1 and "train/entropy" in metrics[-1]
    assert any(
        not torch.equal(a, b) for a, b in zip(before, learner.actor.parameters(), strict=True)
    )


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"critic_warmup": -1}, "critic_warmup >= 0"),
        ({"actor_update_interval": 0}, "actor_update_interval >= 1"),
        ({"actor_objective": "mine"}, "actor_objective must be one of"),
    ],
)
def test_bad_actor_schedule_values_are_refused(overrides, message):
    with pytest.raises(ValueError, match=message):
        tiny_learner(tiny_env(), **overrides)


def test_recurrent_actors_unroll_a_gru_over_the_view_history(tmp_path):
    summary = train(
        compose([*FORMATION, "env.history=true", "algo.recurrent=true", "algo.critic=pooled"]),
        tmp_path,
    )
    assert summary["frames"] == 32 and 0.0 <= summary["eval"]["coverage"] <= 1.0
    env = FormationEnv(
        num_envs=1, height=6, width=6, n_agents=2, view_radius=1, max_steps=6, history=True
    )
    learner = tiny_learner(env, recurrent=True)
    assert any(isinstance(module, GRUCell) for module in learner.actor.modules())
    with pytest.raises(ValueError, match="set env.history=true"):
        tiny_learner(tiny_env(), recurrent=True)


def cue_game(stateful: bool, n_rows: int = 128):
    """A two-step memory game for two agents with one shared actor: at step 0 both see a cue
    (+1 or -1 in feature 0); at step 1 only agent 0 still sees it, and each agent gets +1 for
    action 1 (cue +1) or 2 (cue -1) there. The pooled critic sees agent 0's cue at step 1, so it
    can value agent 1's action; agent 1's actor must remember the cue. Returns the learner
    trained on uniform stored actions and each agent's greedy hit rate at step 1."""
    torch.manual_seed(0)
    env = tiny_env(num_envs=n_rows, n_agents=2)
    extra = {"recurrent": True, "sequence_length": 2} if stateful else {}
    learner = tiny_learner(
        env,
        critic="pooled",
        critic_trunk="mlp",
        share_actor_params=True,
        updates_per_batch=200,
        actor_lr=1e-2,
        critic_lr=1e-2,
        tau=0.1,
        hidden_sizes=[32],
        **extra,
    )
    views = torch.zeros_like(env.reset().get(("team0", "observation")))
    cue = torch.randint(0, 2, (n_rows,)) * 2 - 1.0
    seen = torch.zeros(n_rows, 2, 2, env.observation_spec["team0", "features"].shape[-1])
    seen[:, 0, :, 0], seen[:, 1, 0, 0] = cue[:, None], cue  # [row, step, agent, feature]
    goal = torch.where(cue > 0, 1, 2)
    action = torch.randint(0, 5, (n_rows, 2, 2))
    reward = torch.zeros(n_rows, 2, 2, 1)
    reward[:, 1] = (action[:, 1] == goal[:, None]).float()[..., None]
    end = torch.zeros(n_rows, 2, 2, 1, dtype=torch.bool)
    end[:, 1] = True
    observation = views.unsqueeze(1).expand(n_rows, 2, *views.shape[1:])
    following = seen[:, [1, 1]]
    steps = TensorDict(
        {
            "team0": {
                "observation": observation,
                "features": seen,
                "action": action,
                "mask": torch.ones(n_rows, 2, 2, dtype=torch.bool),
            },
            "next": {
                "team0": {
                    "observation": observation,
                    "features": following,
                    "reward": reward,
                    "done": end,
                    "terminated": end,
                }
            },
        },
        batch_size=[n_rows, 2],
    )
    if stateful:
        steps.batch_size = [n_rows]
        steps.set("is_init", torch.tensor([True, False]).expand(n_rows, 2))
        steps.set("rnn_state", torch.zeros(n_rows, 2, learner.actor.net.hidden))
    learner.buffer.extend(steps if stateful else steps.reshape(-1))
    learner.update(10**6)
    policy, state = learner.policy(explore=False), {}
    for step, starts in ((0, True), (1, False)):
        td = TensorDict(
            {"team0": {"observation": views, "features": seen[:, step], **state}},
            batch_size=[n_rows],
        )
        td.set("is_init", torch.full((n_rows, 1), starts))
        policy(td)
        if stateful:
            state = {"rnn_state": td.get(("next", "team0", "rnn_state"))}
    hits = td.get(("team0", "action")) == goal[:, None]
    return learner, hits.float().mean(0).tolist()


def test_stateful_actors_remember_a_cue_that_a_feed_forward_actor_cannot():
    _, feed_forward = cue_game(stateful=False)
    assert feed_forward[0] > 0.95 and feed_forward[1] < 0.7  # agent 1 no longer sees the cue
    learner, stateful = cue_game(stateful=True)
    assert type(learner).__name__ == "SequenceMADDPGLearner"
    assert stateful[0] > 0.95 and stateful[1] > 0.95


def test_stateful_actors_train_on_sequences_and_evaluate_on_more_agents(tmp_path):
    extra = ["algo.recurrent=true", "algo.sequence_length=4", "algo.burn_in=1", "algo.n_step=1"]
    summary = train(compose([*FORMATION, *extra, "algo.buffer.kind=prioritized"]), tmp_path)
    rows = read_metrics(tmp_path / "metrics.csv")
    assert summary["frames"] == 32 and rows[-1]["train/updates"] == 4
    # 8 sequences of 3 agents, 3 trained steps each, per update; 16 frames of 3 agents a batch
    assert rows[-1]["train/replay_ratio"] == pytest.approx(4 * 8 * 3 * 3 / (32 * 3))
    fields = evaluate_run(tmp_path, ["env.n_landmarks=9", "env.height=10", "env.width=10"])
    assert 0.0 <= fields["coverage"] <= 1.0
    env = tiny_env()
    learner = tiny_learner(env, recurrent=True, sequence_length=4, burn_in=3)
    collect(learner, env, iterations=1)  # 4 steps per sub-env
    sample = learner._minibatch()
    assert sample.batch_size == (8, 4) and not sample["team0", "mask"][:, :3].any()


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"sequence_length": 2}, "positive with recurrent=true"),
        ({"recurrent": True, "sequence_length": -1}, "sequence_length must be 0"),
        (
            {"recurrent": True, "sequence_length": 2, "burn_in": 2},
            r"burn_in must be in \[0, sequence_length=2\)",
        ),
    ],
)
def test_bad_sequence_values_are_refused(overrides, message):
    with pytest.raises(ValueError, match=message):
        tiny_learner(tiny_env(), **overrides)


def test_a_sequence_length_must_divide_the_collectors_steps():
    learner = tiny_learner(tiny_env(), recurrent=True, sequence_length=4)
    with pytest.raises(ValueError, match="sequence_length=4 must divide the collector's 6 steps"):
        learner.check_batch(6)


@pytest.mark.parametrize("learning_starts, updates", [(8, 1), (9, 0)])
def test_learning_starts_counts_the_team_steps_of_stored_sequences(learning_starts, updates):
    env = tiny_env()
    learner = tiny_learner(env, recurrent=True, sequence_length=2, learning_starts=learning_starts)
    metrics = collect(learner, env, iterations=1)  # 2 sub-envs x 4 steps: 4 sequences of 2
    assert metrics[-1]["train/buffer_size"] == 4 and metrics[-1]["train/updates"] == updates
