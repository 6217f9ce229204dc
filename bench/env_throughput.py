"""Environment throughput: agent-steps per second with observations (prints one JSON document).

Cases (each runs in its own subprocess, so ``peak_rss_mb`` is that case's own peak):

- ``formation``: FormationEnv 150x150, 700 agents, view radius 4;
- ``battle``: BattleEnv 100x100, 400 per team, view radius 6 (MAgent2's 13x13 views);
  both at several ``num_envs``, measured three ways: ``raw`` (``env._step`` on preset random
  actions), ``step`` (``env.step_and_maybe_reset``, what collectors call) and ``collector``
  (a torchrl ``Collector`` with a random policy; ``frames_per_batch`` counts env batch
  elements, so agent-steps = frames x agents);
- ``magent2``: MAgent2 ``battle_v4`` at map size 100 (it places 400 per team there), through
  its C++ engine directly (``GridWorld`` set_action / step / get_reward / get_observation /
  clear_dead) and through the PettingZoo parallel API, when magent2 is installed.

Agent-steps count every agent slot an env returns an observation for (dead BattleEnv agents
get an all-zero view, so their slots count; MAgent2 drops its dead, so only the living count
there; ``alive_share`` says how many were alive on average). Random actions throughout.
Each number is the median of three timed trials (``best`` is the fastest). Torch and OpenMP
use ``--threads`` threads (default 2). Run ``python bench/env_throughput.py [--quick]``;
``--quick`` uses small sizes for a smoke run.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from typing import Any

FULL_SIZES = {
    "formation": {"height": 150, "width": 150, "n_agents": 700, "view_radius": 4},
    "battle": {"height": 100, "width": 100, "n_per_team": 400, "view_radius": 6},
    "magent2_map_size": 100,
    "num_envs": [1, 4, 16],
    "steps": 60,
    "collector_batches": 4,
}
QUICK_SIZES = {
    "formation": {"height": 30, "width": 30, "n_agents": 60, "view_radius": 2},
    "battle": {"height": 30, "width": 30, "n_per_team": 40, "view_radius": 3},
    "magent2_map_size": 30,
    "num_envs": [1, 2],
    "steps": 10,
    "collector_batches": 2,
}
TRIALS = 3


def rss_mb() -> float:
    """Peak resident set size of this process so far, in MiB."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def timed_trials(run_steps, steps: int, trials: int = TRIALS) -> tuple[list[float], list[float]]:
    """Agent-steps per wall-clock second and per CPU second of this process, one per trial of
    ``run_steps(steps)`` (which returns the agent-steps it made)."""
    wall, cpu = [], []
    for _ in range(trials):
        start, start_cpu = time.perf_counter(), time.process_time()
        agent_steps = run_steps(steps)
        wall.append(agent_steps / (time.perf_counter() - start))
        cpu.append(agent_steps / max(time.process_time() - start_cpu, 1e-9))
    return wall, cpu


def summarize(rates: tuple[list[float], list[float]], agents_per_step: float) -> dict:
    """Median wall-clock rate, fastest trial, and the rate per CPU-second of this process
    (less sensitive to other processes on the machine)."""
    wall, cpu = rates
    median = statistics.median(wall)
    return {
        "ms_per_step": round(agents_per_step / median * 1e3, 3),
        "agent_steps_per_s": round(median),
        "best_agent_steps_per_s": round(max(wall)),
        "agent_steps_per_cpu_s": round(statistics.median(cpu)),
    }


def make_env(name: str, sizes: dict, num_envs: int):
    if name == "battle":
        from phalanx.envs.battle import BattleEnv

        return BattleEnv(num_envs=num_envs, max_steps=1000, seed=0, **sizes["battle"])
    from phalanx.envs.formation import FormationEnv

    return FormationEnv(num_envs=num_envs, max_steps=1000, seed=0, **sizes["formation"])


def tensor_bytes(obj: Any) -> int:
    """Bytes of the tensors held as attributes of ``obj`` (an env's state and buffers)."""
    import torch

    return sum(v.numel() * v.element_size() for v in vars(obj).values() if torch.is_tensor(v))


def phalanx_runner(env, mode: str, alive_counts: list[float]):
    """``run_steps(count) -> agent-steps`` on preset random actions: ``raw`` calls
    ``env._step``, ``step`` calls ``env.step_and_maybe_reset`` (what collectors call)."""
    agents = sum(len(agents) for agents in env.group_map.values()) * env.num_envs
    actions = [env.full_action_spec.rand() for _ in range(8)]
    state = {"td": env.reset()}

    def alive_share(td) -> float:
        flags = [td[group, env.flag_key].float().mean().item() for group in env.group_map]
        return statistics.mean(flags)

    def run_steps(count: int) -> int:
        current = state["td"]
        for i in range(count):
            if mode == "raw":
                current = env._step(actions[i % 8])
            else:
                current.update(actions[i % 8])
                _, current = env.step_and_maybe_reset(current)
        if mode != "raw":
            state["td"] = current
        alive_counts.append(alive_share(current))
        return count * agents

    return run_steps


def run_phalanx(name: str, mode: str, num_envs: int, sizes: dict) -> dict:
    import torch

    env = make_env(name, sizes, num_envs)
    agents = sum(len(agents) for agents in env.group_map.values()) * num_envs
    out_bytes = env.reset().bytes()
    if mode == "collector":
        return run_collector(env, agents, sizes) | {"obs_bytes_per_step": out_bytes}
    alive_counts: list[float] = []
    run_steps = phalanx_runner(env, mode, alive_counts)
    run_steps(3)
    rates = timed_trials(run_steps, sizes["steps"])
    share = statistics.mean(alive_counts)
    if name == "formation":
        share = 1.0 - share  # the formation flag is "committed": report the share still moving
    return summarize(rates, agents) | {
        "agents_per_step": agents,
        "alive_share": round(share, 3),
        "obs_bytes_per_step": out_bytes,
        "env_tensor_bytes": tensor_bytes(env),
        "torch_threads": torch.get_num_threads(),
    }


def run_collector(env, agents: int, sizes: dict) -> dict:
    from torchrl.collectors import Collector

    steps_per_batch = max(2, sizes["steps"] // 4)
    frames_per_batch = env.num_envs * steps_per_batch
    collector = Collector(env, policy=None, frames_per_batch=frames_per_batch, total_frames=-1)
    iterator = iter(collector)
    batch = next(iterator)  # warm-up batch (allocates the collector's buffers)

    def run_steps(batches: int) -> int:
        for _ in range(batches):
            next(iterator)
        return batches * steps_per_batch * agents

    rates = timed_trials(run_steps, sizes["collector_batches"])
    collector.shutdown()
    return summarize(rates, agents) | {
        "agents_per_step": agents,
        "frames_per_batch": frames_per_batch,
        "collector_batch_bytes": batch.bytes(),
    }


def magent2_runner(mode: str, sizes: dict, counts: list[int]):
    """MAgent2 battle_v4 ``run_steps(count) -> agent-steps`` (its living agents), through the
    C++ ``GridWorld`` (``engine``) or the PettingZoo parallel API (``pz``)."""
    import numpy as np

    try:
        from magent2.environments import battle_v4
    except ImportError as error:
        raise ImportError("magent2 is not installed: pip install 'phalanx[magent2]'") from error
    env = battle_v4.parallel_env(map_size=sizes["magent2_map_size"], max_cycles=100_000)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    grid, handles = env.env, env.handles
    n_actions = grid.get_action_space(handles[0])[0]

    def engine_steps(count: int) -> int:
        total = 0
        for _ in range(count):
            for handle in handles:
                n = grid.get_num(handle)
                total += n
                grid.set_action(handle, rng.integers(0, n_actions, n, dtype=np.int32))
            grid.step()
            for handle in handles:
                grid.get_reward(handle)
                grid.get_observation(handle)
            grid.clear_dead()
        counts.append(total / count)
        return total

    def pz_steps(count: int) -> int:
        total = 0
        for _ in range(count):
            agents = env.agents
            draws = rng.integers(0, n_actions, len(agents))
            env.step({agent: int(a) for agent, a in zip(agents, draws, strict=True)})
            total += len(agents)
        counts.append(total / count)
        return total

    return (engine_steps if mode == "engine" else pz_steps), env


def run_magent2(mode: str, sizes: dict) -> dict:
    import numpy as np

    counts: list[int] = []
    run_steps, env = magent2_runner(mode, sizes, counts)
    start_agents = len(env.agents)
    run_steps(3)
    counts.clear()
    rates = timed_trials(run_steps, sizes["steps"])
    view_shape = env.observation_space(env.possible_agents[0]).shape
    agents = statistics.mean(counts)
    return summarize(rates, agents) | {
        "agents_at_start": start_agents,
        "agents_per_step": round(agents, 1),
        "alive_share": round(agents / start_agents, 3),
        "view_shape": list(view_shape),
        "obs_bytes_per_step": int(agents * np.prod(view_shape) * 4),
    }


def run_paired(sizes: dict, num_envs: int, rounds: int = 5) -> dict:
    """BattleEnv (``num_envs``, raw and step) and MAgent2 (engine and PettingZoo) measured in
    turns in one process, so that load from other processes hits all four alike; ratios are
    the medians of the per-round ratios."""
    unused: list = []
    runners = {
        "battle_raw": phalanx_runner(make_env("battle", sizes, num_envs), "raw", unused),
        "battle_step": phalanx_runner(make_env("battle", sizes, num_envs), "step", unused),
        "magent2_engine": magent2_runner("engine", sizes, unused)[0],
        "magent2_pz": magent2_runner("pz", sizes, unused)[0],
    }
    for run_steps in runners.values():
        run_steps(3)
    wall: dict[str, list[float]] = {name: [] for name in runners}
    cpu: dict[str, list[float]] = {name: [] for name in runners}
    # Similar agent-steps per turn: MAgent2 runs one env, BattleEnv num_envs at once.
    steps = {name: sizes["steps"] * (num_envs if "magent2" in name else 1) for name in runners}
    for _ in range(rounds):
        for name, run_steps in runners.items():
            round_wall, round_cpu = timed_trials(run_steps, steps[name], trials=1)
            wall[name] += round_wall
            cpu[name] += round_cpu
    out: dict[str, Any] = {"rounds": rounds}
    for name in runners:
        out[f"{name}_agent_steps_per_s"] = round(statistics.median(wall[name]))
        out[f"{name}_agent_steps_per_cpu_s"] = round(statistics.median(cpu[name]))
    for ours, theirs in itertools.product(("battle_raw", "battle_step"), ("engine", "pz")):
        for clock, rates in (("wall", wall), ("cpu", cpu)):
            per_round = [
                a / b for a, b in zip(rates[ours], rates[f"magent2_{theirs}"], strict=True)
            ]
            out[f"{ours}_vs_magent2_{theirs}_{clock}"] = round(statistics.median(per_round), 2)
    return out


def run_case(case: dict) -> dict:
    import torch

    torch.set_num_threads(case["threads"])
    sizes = QUICK_SIZES if case["quick"] else FULL_SIZES
    rss_before = rss_mb()
    if case["env"] == "paired":
        result = run_paired(sizes, case["num_envs"])
    elif case["env"] == "magent2":
        result = run_magent2(case["mode"], sizes)
    else:
        result = run_phalanx(case["env"], case["mode"], case["num_envs"], sizes)
    return (
        case
        | result
        | {
            "rss_after_imports_mb": round(rss_before, 1),
            "peak_rss_mb": round(rss_mb(), 1),
        }
    )


def cases(quick: bool, threads: int, skip_magent2: bool) -> list[dict]:
    sizes = QUICK_SIZES if quick else FULL_SIZES
    listed = []
    for env in ("battle", "formation"):
        for mode in ("raw", "step", "collector"):
            for num_envs in sizes["num_envs"]:
                listed.append({"env": env, "mode": mode, "num_envs": num_envs})
    if not skip_magent2:
        listed += [{"env": "magent2", "mode": mode, "num_envs": 1} for mode in ("engine", "pz")]
        listed += [{"env": "paired", "mode": "turns", "num_envs": b} for b in sizes["num_envs"][1:]]
    return [case | {"quick": quick, "threads": threads} for case in listed]


def spawn(case: dict) -> dict:
    env = os.environ | {"OMP_NUM_THREADS": str(case["threads"]), "MKL_NUM_THREADS": "1"}
    done = subprocess.run(
        [sys.executable, __file__, "--case", json.dumps(case)],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    lines = done.stdout.strip().splitlines()
    if done.returncode != 0 or not lines:
        return case | {"error": done.stderr.strip().splitlines()[-1:] or ["no output"]}
    return json.loads(lines[-1])


def ratios(results: list[dict]) -> dict[str, float]:
    """BattleEnv (its best ``num_envs``) over MAgent2, from the separate cases, by wall-clock
    and CPU-time rates; the ``paired`` case has the same ratios measured in turns."""

    def rate(env: str, mode: str, key: str) -> float | None:
        rates = [r.get(key) for r in results if (r["env"], r["mode"]) == (env, mode)]
        rates = [r for r in rates if r]
        return max(rates) if rates else None

    out = {}
    for key, clock in (("agent_steps_per_s", "wall"), ("agent_steps_per_cpu_s", "cpu")):
        for mode, theirs in itertools.product(("raw", "step", "collector"), ("engine", "pz")):
            ours, base = rate("battle", mode, key), rate("magent2", theirs, key)
            if ours and base:
                out[f"battle_{mode}_vs_magent2_{theirs}_{clock}"] = round(ours / base, 2)
    return out


def machine(threads: int) -> dict:
    import torch

    cpu = platform.processor()
    try:
        with open("/proc/cpuinfo") as info:
            cpu = next(line.split(":", 1)[1].strip() for line in info if "model name" in line)
    except (OSError, StopIteration):
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "threads": threads,
        "python": platform.python_version(),
        "torch": torch.__version__,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes, a smoke run")
    parser.add_argument("--threads", type=int, default=2, help="torch/OpenMP threads")
    parser.add_argument("--skip-magent2", action="store_true", help="leave MAgent2 out")
    parser.add_argument("--only", choices=["battle", "formation", "magent2"], default=None)
    parser.add_argument("--case", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.case:
        print(json.dumps(run_case(json.loads(args.case))))
        return
    listed = cases(args.quick, args.threads, args.skip_magent2)
    if args.only:
        listed = [case for case in listed if case["env"] == args.only]
    started = time.time()
    results = [spawn(case) for case in listed]
    document = {
        "benchmark": "env_throughput",
        "quick": args.quick,
        "machine": machine(args.threads),
        "sizes": QUICK_SIZES if args.quick else FULL_SIZES,
        "results": results,
        "ratios": ratios(results),
        "wall_time_s": round(time.time() - started, 1),
    }
    print(json.dumps(document, indent=1))


if __name__ == "__main__":
    main()
