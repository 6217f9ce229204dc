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


def timed_trials(run_steps, steps: int) -> tuple[list[float], list[float]]:
    """Wall and CPU seconds per step of ``TRIALS`` calls of ``run_steps(steps)``."""
    wall, cpu = [], []
    for _ in range(TRIALS):
        start, start_cpu = time.perf_counter(), time.process_time()
        run_steps(steps)
        wall.append((time.perf_counter() - start) / steps)
        cpu.append((time.process_time() - start_cpu) / steps)
    return wall, cpu


def summarize(timings: tuple[list[float], list[float]], agents_per_step: float) -> dict:
    """Median wall-clock rate, fastest trial, and the rate per CPU-second of this process
    (less sensitive to other processes on the machine)."""
    wall, cpu = timings
    median = statistics.median(wall)
    return {
        "ms_per_step": round(median * 1e3, 3),
        "agent_steps_per_s": round(agents_per_step / median),
        "best_agent_steps_per_s": round(agents_per_step / min(wall)),
        "agent_steps_per_cpu_s": round(agents_per_step / statistics.median(cpu)),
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


def run_phalanx(name: str, mode: str, num_envs: int, sizes: dict) -> dict:
    import torch

    env = make_env(name, sizes, num_envs)
    agents = sum(len(agents) for agents in env.group_map.values()) * num_envs
    td = env.reset()
    out_bytes = td.bytes()
    steps = sizes["steps"]
    flag = env.flag_key
    alive_counts: list[float] = []
    if mode == "collector":
        return run_collector(env, agents, sizes) | {"obs_bytes_per_step": out_bytes}
    actions = [env.full_action_spec.rand() for _ in range(8)]
    if mode == "raw":

        def run_steps(count: int) -> None:
            for i in range(count):
                out = env._step(actions[i % 8])
            alive_counts.append(sum(out[g, flag].float().mean().item() for g in env.group_map))

    else:
        state = {"td": td}

        def run_steps(count: int) -> None:
            current = state["td"]
            for i in range(count):
                current.update(actions[i % 8])
                _, current = env.step_and_maybe_reset(current)
            state["td"] = current
            alive_counts.append(sum(current[g, flag].float().mean().item() for g in env.group_map))

    run_steps(3)
    timings = timed_trials(run_steps, steps)
    share = statistics.mean(alive_counts) / len(env.group_map)
    if name == "formation":
        share = 1.0 - share  # the formation flag is "committed": report the share still moving
    return summarize(timings, agents) | {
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
    batches = sizes["collector_batches"]
    collector = Collector(env, policy=None, frames_per_batch=frames_per_batch, total_frames=-1)
    iterator = iter(collector)
    batch = next(iterator)  # warm-up batch (allocates the collector's buffers)
    batch_bytes = batch.bytes()
    wall, cpu = [], []
    for _ in range(TRIALS):
        start, start_cpu = time.perf_counter(), time.process_time()
        for _ in range(batches):
            next(iterator)
        wall.append((time.perf_counter() - start) / (batches * steps_per_batch))
        cpu.append((time.process_time() - start_cpu) / (batches * steps_per_batch))
    collector.shutdown()
    return summarize((wall, cpu), agents) | {
        "agents_per_step": agents,
        "frames_per_batch": frames_per_batch,
        "collector_batch_bytes": batch_bytes,
    }


def run_magent2(mode: str, sizes: dict) -> dict:
    import numpy as np

    try:
        from magent2.environments import battle_v4
    except ImportError as error:
        raise ImportError("magent2 is not installed: pip install 'phalanx[magent2]'") from error
    env = battle_v4.parallel_env(map_size=sizes["magent2_map_size"], max_cycles=100_000)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    steps = sizes["steps"]
    counts: list[int] = []
    if mode == "engine":
        grid, handles = env.env, env.handles
        n_actions = grid.get_action_space(handles[0])[0]

        def run_steps(count: int) -> None:
            for _ in range(count):
                total = 0
                for handle in handles:
                    n = grid.get_num(handle)
                    total += n
                    grid.set_action(handle, rng.integers(0, n_actions, n, dtype=np.int32))
                grid.step()
                for handle in handles:
                    grid.get_reward(handle)
                    grid.get_observation(handle)
                grid.clear_dead()
                counts.append(total)

    else:
        n_actions = env.action_space(env.agents[0]).n

        def run_steps(count: int) -> None:
            for _ in range(count):
                agents = env.agents
                draws = rng.integers(0, n_actions, len(agents))
                env.step({agent: int(a) for agent, a in zip(agents, draws, strict=True)})
                counts.append(len(agents))

    start_agents = len(env.agents)
    run_steps(3)
    counts.clear()
    wall, cpu = [], []
    for _ in range(TRIALS):
        first = len(counts)
        start, start_cpu = time.perf_counter(), time.process_time()
        run_steps(steps)
        wall.append((time.perf_counter() - start) / sum(counts[first:]))
        cpu.append((time.process_time() - start_cpu) / sum(counts[first:]))
    median = statistics.median(wall)
    view_shape = env.observation_space(env.possible_agents[0]).shape
    return {
        "ms_per_step": round(median * statistics.mean(counts) * 1e3, 3),
        "agent_steps_per_s": round(1 / median),
        "best_agent_steps_per_s": round(1 / min(wall)),
        "agent_steps_per_cpu_s": round(1 / statistics.median(cpu)),
        "agents_at_start": start_agents,
        "agents_per_step": round(statistics.mean(counts), 1),
        "alive_share": round(statistics.mean(counts) / start_agents, 3),
        "view_shape": list(view_shape),
        "obs_bytes_per_step": int(statistics.mean(counts) * np.prod(view_shape) * 4),
    }


def run_case(case: dict) -> dict:
    import torch

    torch.set_num_threads(case["threads"])
    sizes = QUICK_SIZES if case["quick"] else FULL_SIZES
    rss_before = rss_mb()
    if case["env"] == "magent2":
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
    def rate(env: str, mode: str) -> float | None:
        rates = [r["agent_steps_per_s"] for r in results if (r["env"], r["mode"]) == (env, mode)]
        rates = [r for r in rates if r]
        return max(rates) if rates else None

    out = {}
    engine, pz = rate("magent2", "engine"), rate("magent2", "pz")
    for mode in ("raw", "step", "collector"):
        battle = rate("battle", mode)
        if battle and engine:
            out[f"battle_{mode}_best_num_envs_vs_magent2_engine"] = round(battle / engine, 2)
        if battle and pz:
            out[f"battle_{mode}_best_num_envs_vs_magent2_pettingzoo"] = round(battle / pz, 2)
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
