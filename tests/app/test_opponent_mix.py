"""Mixed opponents (``self+scripted``, ``self+random``, ``self+scripted+random``): the bots
drive blue in the first sub-envs, split between them, self-play elsewhere."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict
from tensordict.nn import TensorDictModuleBase

from phalanx.config import compose, validate
from phalanx.teams import MaskedPolicy, MixedOpponent, bot_envs, bot_index, joint_policy


class _Constant(TensorDictModuleBase):
    """Writes ``value`` as every agent's action of ``group``."""

    def __init__(self, value: int) -> None:
        super().__init__()
        self.value = value
        self.in_keys = [("blue", "observation")]
        self.out_keys = [("blue", "action")]

    def forward(self, tensordict):
        batch, n = tensordict.get(("blue", "observation")).shape[:2]
        tensordict.set(("blue", "action"), torch.full((batch, n), self.value))
        return tensordict


def _batch(num_envs: int) -> TensorDict:
    obs = torch.zeros(num_envs, 3, 1)
    return TensorDict({("blue", "observation"): obs}, batch_size=[num_envs])


def test_bot_envs_are_the_first_ceil_share() -> None:
    assert bot_envs(8, 0.5).tolist() == [True] * 4 + [False] * 4
    assert bot_envs(5, 0.5).tolist() == [True] * 3 + [False] * 2
    assert not bot_envs(4, 0.0).any() and bot_envs(4, 1.0).all()


def test_mask_keeps_the_bots_actions_in_its_envs_and_the_learners_elsewhere() -> None:
    policy = MaskedPolicy(group="blue", learned=_Constant(1), bots=[_Constant(3)], fraction=0.25)
    action = policy(_batch(8)).get(("blue", "action"))
    assert action.shape == (8, 3)
    assert (action[:2] == 3).all() and (action[2:] == 1).all()


def test_two_bots_split_the_bot_envs_in_order() -> None:
    assert bot_index(8, 0.5, 2).tolist() == [0, 0, 1, 1, -1, -1, -1, -1]
    assert bot_index(8, 0.375, 2).tolist() == [0, 0, 1, -1, -1, -1, -1, -1]
    assert bot_index(4, 1.0, 1).tolist() == [0, 0, 0, 0]
    assert bot_index(4, 0.0, 2).tolist() == [-1] * 4
    bots = [_Constant(3), _Constant(5)]
    policy = MaskedPolicy(group="blue", learned=_Constant(1), bots=bots, fraction=0.5)
    action = policy(_batch(8)).get(("blue", "action"))[:, 0]
    assert action.tolist() == [3, 3, 5, 5, 1, 1, 1, 1]


def test_only_self_play_envs_reach_the_learners_memory() -> None:
    class _Recorder:
        group = "blue"

        def extend(self, batch):
            self.seen = batch.get(("blue", "observation"))[:, 0, 0, 0]

    recorder = _Recorder()
    mixed = MixedOpponent(learner=recorder, bots=[None], fraction=0.5)
    obs = torch.arange(4.0).reshape(4, 1, 1, 1).expand(4, 2, 3, 1)
    mixed.extend(TensorDict({("blue", "observation"): obs}, batch_size=[4, 2]))
    assert recorder.seen.tolist() == [2.0, 3.0]


def test_bad_share_is_one_clear_error(tiny: dict) -> None:
    cfg = compose([*tiny["battle"], "opponent=self+scripted", "opponent_mix=1.5"])
    with pytest.raises(ValueError, match="opponent_mix.*1.5"):
        validate(cfg)


@pytest.mark.parametrize("opponent", ["self+scripted", "self+random", "self+scripted+random"])
def test_mixed_run_trains_both_teams_and_evaluates(
    tmp_path: Path, tiny: dict, opponent: str
) -> None:
    run_dir = tmp_path / "run"
    overrides = [*tiny["battle"], f"opponent={opponent}", "eval.opponent=scripted"]
    summary = tiny["train"](run_dir, overrides)
    assert summary["opponent"] == opponent and summary["frames"] == 120
    states = torch.load(run_dir / "checkpoint.pt", weights_only=False)["learners"]
    assert states["blue"]["n_updates"] > 0 and states["red"]["n_updates"] > 0
    assert len(states["blue"]["mix_bots"]) == len(opponent.split("+")) - 1
    assert OmegaConf.load(run_dir / "config.yaml").opponent_mix == 0.5
    from phalanx.evaluation import evaluate_run

    fields = evaluate_run(run_dir, ["opponent=random", "episodes=2"])
    assert json.loads((run_dir / "eval.json").read_text()) == fields


@pytest.mark.parametrize(
    ("opponent", "bots"),
    [
        ("self+scripted", ["Scripted"]),
        ("self+random", ["Random"]),
        ("self+scripted+random", ["Scripted", "Random"]),
    ],
)
def test_each_mixed_opponent_brings_its_bots(tiny: dict, opponent: str, bots: list) -> None:
    from phalanx.teams import build_learners

    cfg = compose(tiny["battle"])
    env = OmegaConf.to_object(cfg.env).build(num_envs=2, device="cpu", seed=0)
    learners = build_learners(
        env, algo_cfg=cfg.algo, algo_name="dqn", opponent=opponent, device="cpu", seed=0
    )
    blue = learners["blue"]
    assert isinstance(blue, MixedOpponent)
    names = [type(bot.module).__name__ for bot in blue.bots]
    assert [name[: len(prefix)] for name, prefix in zip(names, bots, strict=True)] == bots


def test_a_checkpoint_with_one_mix_bot_state_still_loads() -> None:
    class _State:
        group = "blue"

        def load_state_dict(self, state):
            self.loaded = state

    learner, bot = _State(), _State()
    mixed = MixedOpponent(learner=learner, bots=[bot], fraction=0.5)
    mixed.load_state_dict({"n_updates": 3, "mix_bot": {"seed": 7}})
    assert learner.loaded == {"n_updates": 3} and bot.loaded == {"seed": 7}
    mixed.load_state_dict({"n_updates": 4, "mix_bots": [{"seed": 8}]})
    assert learner.loaded == {"n_updates": 4} and bot.loaded == {"seed": 8}


def test_a_mixed_opponent_evaluates_with_each_members_evaluation_policy() -> None:
    class Member:
        group = "blue"

        def __init__(self, value: int) -> None:
            self.value = value

        def policy(self, explore: bool):
            return _Constant(-1)

        def eval_policy(self, env):
            return _Constant(self.value)

    mixed = MixedOpponent(learner=Member(1), bots=[Member(3)], fraction=0.5)
    joint = joint_policy({"blue": mixed}, explore=False, env=object())
    action = joint(_batch(4)).get(("blue", "action"))[:, 0]
    assert action.tolist() == [3, 3, 1, 1]


def test_the_bot_mix_plays_scripted_then_random_and_reseeds_both(tiny: dict) -> None:
    from phalanx.teams import BotMix, build_learners

    cfg = compose(tiny["battle"])
    env = OmegaConf.to_object(cfg.env).build(num_envs=4, device="cpu", seed=0)
    learners = build_learners(
        env, algo_cfg=cfg.algo, algo_name="dqn", opponent="scripted+random", device="cpu", seed=0
    )
    mix = learners["blue"]
    assert isinstance(mix, BotMix) and not mix.trains
    assert [type(bot.module).__name__[:6] for bot in mix.bots] == ["Script", "Random"]
    assert mix.sub_env_opponents(4) == ["scripted", "scripted", "random", "random"]
    assert mix.sub_env_opponents(3) == ["scripted", "scripted", "random"]  # ceil(3 / 2) scripted
    td = env.reset()
    mix.policy(explore=False)(td.clone())  # the scripted bot makes its generator when it acts
    saved = mix.state_dict()
    torch.manual_seed(5)  # the random bot draws from torch's global generator
    acted = mix.policy(explore=False)(td.clone()).get(("blue", "action"))
    mix.load_state_dict(saved)
    torch.manual_seed(5)
    alone = [bot.policy(explore=False)(td.clone()).get(("blue", "action")) for bot in mix.bots]
    assert torch.equal(acted[:2], alone[0][:2]) and torch.equal(acted[2:], alone[1][2:])
    # evaluations reseed a bot that learns nothing with one generator state: both restart
    reseed = {"generators": saved["mix_bots"][0]["generators"]}
    mix.load_state_dict(reseed)
    torch.manual_seed(5)
    assert torch.equal(mix.policy(explore=False)(td.clone()).get(("blue", "action")), acted)


@pytest.mark.parametrize("select_by", ["pooled", "worst"])
def test_a_run_validates_against_the_bot_mix(tmp_path: Path, tiny: dict, select_by: str) -> None:
    from phalanx.evaluation import evaluate_run
    from phalanx.outputs import read_metrics

    overrides = [*tiny["battle"], "eval.opponent=scripted+random", "eval.select=best"]
    overrides += ["eval.episodes=4", "eval.final_episodes=4", f"eval.select_by={select_by}"]
    summary = tiny["train"](tmp_path / "run", overrides)
    rows = [row for row in read_metrics(tmp_path / "run" / "metrics.csv") if "eval/steps" in row]
    assert rows
    for row in rows:  # 2 episodes against each bot: the pooled score is their mean
        per_bot = [row["eval/win_rate_vs_scripted"], row["eval/win_rate_vs_random"]]
        assert row["eval/win_rate"] == pytest.approx(sum(per_bot) / 2)
        assert row["eval/return"] == pytest.approx(
            (row["eval/return_vs_scripted"] + row["eval/return_vs_random"]) / 2
        )
    if select_by == "worst":
        scores = [
            min(row["eval/win_rate_vs_scripted"], row["eval/win_rate_vs_random"]) for row in rows
        ]
    else:
        scores = [row["eval/win_rate"] for row in rows]
    chosen = max(range(len(rows)), key=lambda index: (scores[index], index))
    metric = "worst_win_rate" if select_by == "worst" else "win_rate"
    assert summary["selected"]["metric"] == metric
    assert summary["selected"]["iteration"] == rows[chosen]["iteration"]
    assert summary["selected"]["value"] == pytest.approx(scores[chosen])
    fields = evaluate_run(tmp_path / "run", [])
    assert fields["win_rate"] == pytest.approx(summary["eval"]["win_rate"])
    assert {"win_rate_vs_scripted", "win_rate_vs_random"} <= set(summary["eval"])
    assert summary["eval"]["episodes_vs_scripted"] == summary["eval"]["episodes_vs_random"] == 2
    three = evaluate_run(tmp_path / "run", ["episodes=3", "tag=three"])  # rounds of 4 sub-envs
    assert (three["episodes_vs_scripted"], three["episodes_vs_random"]) == (2, 1)
    alone = evaluate_run(tmp_path / "run", ["opponent=scripted", "tag=scripted"])
    assert "win_rate_vs_scripted" not in alone  # one bot: no per-opponent fields
