"""``run_episodes``' optional records on scripted layouts: per-step curves and visit densities."""

from __future__ import annotations

import subprocess
import sys

import pytest
import torch
from phalanx.envs.battle import BattleEnv
from phalanx.envs.formation import FormationEnv
from tensordict import TensorDictBase

from phalanx.evaluation import run_episodes

STAY, RIGHT = 0, 4
TURN_LEFT, SHOOT = 4, 6

#: agent 0 stands next to its landmark, agent 1 three cells away: by walking right and staying
#: on the landmark, agent 0 commits on step 2 and agent 1 on step 4 (the episode then ends).
RACE = """
AL..
A..L
"""


def _walk_right_then_commit(env: FormationEnv):
    """Formation policy: stay on a free landmark (commit), else step right; sub-env 1 waits
    (stays on the floor) on the first step of each episode, so it runs one step behind."""

    def policy(td: TensorDictBase) -> TensorDictBase:
        observation = td.get(("team0", "observation"))
        radius = observation.shape[-1] // 2
        on_landmark = observation[:, :, 2, radius, radius].bool()
        action = torch.where(on_landmark, STAY, RIGHT)
        waits = (env.step_count == 0) & (torch.arange(env.num_envs) == 1)
        action = torch.where(waits.unsqueeze(1), STAY, action)
        return td.set(("team0", "action"), action)

    return policy


def test_coverage_by_step_is_the_mean_over_episodes_with_final_values_held() -> None:
    env = FormationEnv(num_envs=2, layout=RACE, view_radius=1, max_steps=8, seed=0)
    fields, _ = run_episodes(env, _walk_right_then_commit(env), 2, per_step=True)
    # sub-env 0: 0, 0.5, 0.5, 1 (ends on step 4, then held); sub-env 1 one step later.
    assert fields["coverage_by_step"] == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert fields["steps"] == 4.5 and fields["coverage"] == 1.0
    assert "coverage_by_step_std" not in fields and "alive_by_step" not in fields


def test_curves_and_visits_are_off_by_default() -> None:
    env = FormationEnv(num_envs=2, layout=RACE, view_radius=1, max_steps=8, seed=0)
    fields, _ = run_episodes(env, _walk_right_then_commit(env), 3)
    assert all(isinstance(value, float) for value in fields.values())


def test_formation_visits_count_agents_until_they_commit() -> None:
    env = FormationEnv(num_envs=2, layout=RACE, view_radius=1, max_steps=8, seed=0)
    fields, _ = run_episodes(env, _walk_right_then_commit(env), 3, visits=True)
    # After each step: agent 0 stands on (0,1) once (it commits on step 2), agent 1 on (1,1),
    # (1,2) and (1,3) (it commits on step 4); sub-env 1 also counts both spawns after its
    # waiting step. Episodes 1 and 3 ran in sub-env 0, episode 2 in sub-env 1 (the second
    # round's sub-env 1 is dropped): 4 + 6 + 4 = 14 counts.
    counts = [[1, 3, 0, 0], [1, 3, 3, 3]]
    assert fields["visits"] == {"team0": [[count / 14 for count in row] for row in counts]}


#: red_0 and blue_0 face each other and shoot on the first step (hp 1: both die); the others
#: only turn, so they stay on their cells for the three steps of the episode.
STANDOFF = """
RB...
.....
R...B
"""


def _standoff_policy(td: TensorDictBase) -> TensorDictBase:
    action = torch.tensor([[SHOOT, TURN_LEFT]]).expand(td.batch_size[0], 2)
    return td.set(("red", "action"), action).set(("blue", "action"), action.clone())


def test_battle_visits_and_alive_by_step_on_a_standoff() -> None:
    env = BattleEnv(num_envs=2, layout=STANDOFF, view_radius=1, max_steps=3, hp=1, seed=0)
    fields, _ = run_episodes(env, _standoff_policy, 3, per_step=True, visits=True)
    visits = {group: torch.tensor(grid) for group, grid in fields.pop("visits").items()}
    expected = {group: torch.zeros(3, 5, dtype=torch.float64) for group in ("red", "blue")}
    expected["red"][2, 0] = expected["blue"][2, 4] = 1.0
    assert set(visits) == {"red", "blue"}
    for group, grid in visits.items():
        assert torch.equal(grid, expected[group]), group
    assert fields["alive_by_step"] == [0.5, 0.5, 0.5]
    assert fields["steps"] == 3.0 and "coverage_by_step" not in fields


FINISHED_COPY_WAITS = """
import torch
from phalanx.envs.wrappers import make_magent2_battle
from phalanx.evaluation import run_episodes

env = make_magent2_battle(map_size=12, num_envs=2, max_cycles=4, seed=0)
env.base_env._envs[1]._env.max_cycles = 2  # the second copy's episodes end first


def act(td):
    for group in ("red", "blue"):
        td[group, "action"] = torch.randint(0, 21, td[group, "observation"].shape[:2])
    return td


fields, _ = run_episodes(env, act, episodes=2)
print(fields["steps"], fields["steps_std"])
"""


def test_a_finished_magent2_copy_is_not_stepped_while_the_others_play() -> None:
    # MAgent2 segfaults when stepped after its episode ended: a child process, so a crash fails
    pytest.importorskip("magent2")
    done = subprocess.run(
        [sys.executable, "-c", FINISHED_COPY_WAITS], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split()[:2] == ["3.0", "1.0"]  # episodes of 4 and 2 steps


#: agent 0 (top) sees no landmark: it walks right once, then twice into the wall, then stays;
#: agent 1 (bottom) sees its landmark, steps onto it and commits, then no longer counts.
BLIND_WALK = """
A.#......L
..........
..........
AL........
"""


def test_behaviour_rates_of_a_scripted_walk() -> None:
    env = FormationEnv(num_envs=1, layout=BLIND_WALK, view_radius=1, max_steps=4, seed=0)
    plan = torch.tensor([[RIGHT, RIGHT], [RIGHT, STAY], [RIGHT, STAY], [STAY, STAY]])
    step = iter(range(4))

    def policy(td: TensorDictBase) -> TensorDictBase:
        return td.set(("team0", "action"), plan[next(step)].unsqueeze(0))

    fields, _ = run_episodes(env, policy, 1)
    # acting agent-steps: agent 0 four, agent 1 two (it commits on its second step); blind:
    # agent 0's four, of which one stay and two repeats of its last move; moves: agent 0's
    # three (the last two into the wall) and agent 1's one.
    assert fields["blind_share"] == pytest.approx(4 / 6)
    assert fields["blind_stay"] == pytest.approx(1 / 4)
    assert fields["blind_straight"] == pytest.approx(2 / 4)
    assert fields["blocked_moves"] == pytest.approx(2 / 4)
    assert fields["coverage"] == 0.5


def test_battle_evaluations_have_no_behaviour_rates() -> None:
    env = BattleEnv(num_envs=1, height=8, width=8, n_per_team=2, max_steps=3, seed=0)

    def policy(td: TensorDictBase) -> TensorDictBase:
        for group in ("red", "blue"):
            td.set((group, "action"), torch.zeros(1, 2, dtype=torch.int64))
        return td

    fields, _ = run_episodes(env, policy, 1)
    assert "blind_share" not in fields and "win_rate" in fields
