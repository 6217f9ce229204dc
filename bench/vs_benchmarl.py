"""Phalanx's learners next to BenchMARL's on one VMAS task, at the same frame budget (prints JSON;
not a test).

The task is VMAS ``navigation`` with discrete actions, 3 agents, 100 steps and BenchMARL's task
values (``shared_rew: false``, the rest VMAS's defaults). BenchMARL 1.5.2 needs torchrl < 0.12,
so it runs from its own virtual environment (``--venv``; made with ``torch==2.9.1
benchmarl==1.5.2 vmas==1.5.2`` when missing: several GB, about ten minutes). Every method trains
``--frames`` env frames (one frame = one step of one VMAS sub-env, all agents: both frameworks
count the same way) on each seed, then its deterministic policy plays ``--episodes`` episodes;
the score is the episode return averaged over agents (BenchMARL's ``return``, Phalanx's
``eval/return``). The data flow is BenchMARL's off-policy experiment for every method:
iterations of 6,000 frames from 10 sub-envs, then 1,000 optimizer steps on 128 team
transitions (Phalanx's ``centralized`` and ``maddpg``, which sample team transitions) or on
384 agent transitions (Phalanx's ``dqn``/``ddqn``, which sample single agents': the same 64
agent-transitions per frame). Each framework keeps its own learning values (BenchMARL's
``base_experiment``; Phalanx's quick preset: learning rates, gamma, targets, exploration).
``frames_per_s`` is the wall-clock rate of training and evaluation together.

    python bench/vs_benchmarl.py --frames 60000 --seeds 0 1 2 --out results/vs_benchmarl
    python bench/vs_benchmarl.py --phalanx ddqn random --benchmarl iql --seeds 0
    python bench/vs_benchmarl.py --phalanx centralized --benchmarl qmix --out results/vs_benchmarl \
        --update   # rerun some methods into an archived report; the others' entries stay
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

from phalanx.cli import stop

#: BenchMARL's task values of vmas/navigation that differ from VMAS's defaults.
TASK = {"n_agents": 3, "max_steps": 100, "shared_rew": False}
#: how Phalanx's ``env=vmas`` takes them: its own keys, the rest as scenario arguments.
PHALANX_TASK = ["env.n_agents=3", "env.max_steps=100", "env.extra={shared_rew: false}"]
BENCHMARL_ALGOS = ("iql", "vdn", "qmix")
PHALANX_ALGOS = ("dqn", "ddqn", "maddpg", "centralized", "random")
#: BenchMARL's off-policy defaults (experiment/base_experiment.yaml): frames per iteration,
#: optimizer steps per iteration and their batch size.
BENCHMARL_BATCH, BENCHMARL_STEPS, BENCHMARL_SAMPLES, BENCHMARL_ENVS = 6000, 1000, 128, 10
#: Phalanx's minibatch per algorithm for BenchMARL's agent-transitions per step (3 agents).
PHALANX_BATCH = {"dqn": 3 * 128, "ddqn": 3 * 128, "maddpg": 128, "centralized": 128}
PINS = ("torch==2.9.1", "benchmarl==1.5.2", "vmas==1.5.2")


def fail(message: str) -> None:
    """Stop with one sentence on stderr and the CLI's usage exit code."""
    stop("vs_benchmarl.py", message)


def ensure_venv(venv: Path) -> Path:
    """The venv's python, with BenchMARL installed (made when missing)."""
    python = venv / "bin" / "python"
    check = [str(python), "-c", "import benchmarl, vmas"]
    if python.exists() and subprocess.run(check, capture_output=True).returncode == 0:
        return python
    print(f"vs_benchmarl: installing {' '.join(PINS)} into {venv} ...", file=sys.stderr)
    steps = [
        [sys.executable, "-m", "venv", str(venv)],
        [str(python), "-m", "pip", "install", "-q", *PINS],
    ]
    for step in steps:
        done = subprocess.run(step, capture_output=True, text=True)
        if done.returncode != 0:
            tail = done.stderr.strip().splitlines()[-1:] or ["(no output)"]
            fail(f"could not set up BenchMARL in {venv} ({' '.join(step[:3])}): {tail[0]}")
    return python


def run_benchmarl(python: Path, algo: str, seed: int, frames: int, root: Path) -> dict:
    """One BenchMARL run; its final evaluation's mean return and its wall time."""
    folder = root / f"benchmarl_{algo}_s{seed}"
    folder.mkdir(parents=True, exist_ok=True)
    overrides = [
        f"algorithm={algo}",
        "task=vmas/navigation",
        *(f"task.{key}={str(value).lower()}" for key, value in TASK.items()),
        "experiment.prefer_continuous_actions=false",
        f"experiment.max_n_frames={frames}",
        f"experiment.evaluation_interval={frames}",
        "experiment.evaluation_episodes=10",
        "experiment.loggers=[]",
        "experiment.create_json=true",
        "experiment.render=false",
        "experiment.sampling_device=cpu",
        "experiment.train_device=cpu",
        "experiment.buffer_device=cpu",
        f"experiment.save_folder={folder}",
        f"seed={seed}",
    ]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    started = time.perf_counter()
    done = subprocess.run(
        [str(python), "-m", "benchmarl.run", *overrides],
        capture_output=True,
        text=True,
        env=env,
        cwd=folder,
    )
    seconds = time.perf_counter() - started
    if done.returncode != 0:
        tail = done.stderr.strip().splitlines()[-1:] or ["(no output)"]
        fail(f"BenchMARL {algo} seed {seed} failed: {tail[0]}")
    results = sorted(folder.glob("*/*.json"))
    if not results:
        fail(f"BenchMARL {algo} seed {seed} wrote no evaluation json under {folder}.")
    seeds = json.loads(results[-1].read_text())["vmas"]["navigation"][algo]
    steps = seeds[f"seed_{seed}"]
    last = max((key for key in steps if key.startswith("step_")), key=lambda k: int(k[5:]))
    returns = steps[last]["return"]
    return {"return": statistics.fmean(returns), "seconds": seconds}


def run_phalanx(algo: str, seed: int, frames: int, root: Path, episodes: int) -> dict:
    """One Phalanx run (quick preset); its final evaluation's mean return and its wall time."""
    run_dir = root / f"phalanx_{algo}_s{seed}"
    overrides = [
        "env=vmas",
        *PHALANX_TASK,
        f"algo={algo}",
        "experiment=quick",
        f"collector.num_envs={BENCHMARL_ENVS}",
        f"collector.frames_per_batch={BENCHMARL_BATCH}",
        *(
            [f"algo.updates_per_batch={BENCHMARL_STEPS}", f"algo.buffer.batch_size={batch}"]
            if (batch := PHALANX_BATCH.get(algo))
            else []
        ),
        f"train.total_frames={frames}",
        f"eval.every={10**9}",
        f"eval.final_episodes={episodes}",
        "eval.gif=false",
        "train.progress=false",
        "threads=1",
        f"seed={seed}",
        f"hydra.run.dir={run_dir}",
    ]
    started = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "phalanx", "train", *overrides],
        capture_output=True,
        text=True,
        env={**os.environ, "OMP_NUM_THREADS": "1", "RL_WARNINGS": "False"},
    )
    seconds = time.perf_counter() - started
    if done.returncode != 0:
        tail = done.stderr.strip().splitlines()[-1:] or ["(no output)"]
        fail(f"Phalanx {algo} seed {seed} failed: {tail[0]}")
    summary = json.loads((run_dir / "summary.json").read_text())
    return {"return": summary["eval"]["return"], "seconds": seconds, "run_dir": str(run_dir)}


def read_previous(args: argparse.Namespace) -> dict:
    """The report in ``--out`` that ``--update`` amends; it must have the same budget."""
    path = args.out / "vs_benchmarl.json"
    try:
        previous = json.loads(path.read_text())
    except (OSError, ValueError) as error:
        fail(f"--update needs a readable report at {path}: {error}")
    for key, value in (("frames", args.frames), ("seeds", args.seeds), ("episodes", args.episodes)):
        if previous.get(key) != value:
            fail(f"--update: {path} has {key}={previous.get(key)!r}, this run {value!r}.")
    if "command" in previous:
        previous["commands"] = [previous.pop("command")]
    return previous


def summarize(runs: list[dict], frames: int) -> dict:
    returns = [run["return"] for run in runs]
    std = statistics.stdev(returns) if len(returns) > 1 else 0.0
    seconds = sum(run["seconds"] for run in runs)
    return {
        "return": {"mean": round(statistics.fmean(returns), 3), "std": round(std, 3)},
        "runs": [round(value, 3) for value in returns],
        "frames_per_s": round(frames * len(runs) / seconds, 1),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=60_000)
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--phalanx", nargs="*", default=list(PHALANX_ALGOS))
    parser.add_argument("--benchmarl", nargs="*", default=list(BENCHMARL_ALGOS))
    parser.add_argument("--venv", type=Path, default=Path(".venv-benchmarl"))
    parser.add_argument("--out", type=Path, default=Path("runs/vs_benchmarl"))
    parser.add_argument(
        "--update",
        action="store_true",
        help="replace only the methods run here in --out's report (same frames, seeds, episodes)",
    )
    args = parser.parse_args()
    if args.frames < BENCHMARL_BATCH or args.frames % BENCHMARL_BATCH:
        fail(f"--frames must be a positive multiple of {BENCHMARL_BATCH}, got {args.frames}.")
    unknown = sorted(set(args.phalanx) - set(PHALANX_ALGOS)) + sorted(
        set(args.benchmarl) - set(BENCHMARL_ALGOS)
    )
    if unknown:
        fail(f"unknown method {unknown[0]!r}; choose from {PHALANX_ALGOS + BENCHMARL_ALGOS}.")
    previous = read_previous(args) if args.update else {}
    python = ensure_venv(args.venv) if args.benchmarl else None
    results: dict[str, dict] = {}
    for algo in args.phalanx:
        runs = [run_phalanx(algo, s, args.frames, args.out, args.episodes) for s in args.seeds]
        results[f"phalanx/{algo}"] = summarize(runs, args.frames)
    for algo in args.benchmarl:
        runs = [run_benchmarl(python, algo, s, args.frames, args.out) for s in args.seeds]
        results[f"benchmarl/{algo}"] = summarize(runs, args.frames)
    command = " ".join(["python bench/vs_benchmarl.py", *sys.argv[1:]])
    report = {
        **previous,
        "commands": [*previous.get("commands", []), command],
        "task": {"env": "vmas/navigation", **TASK, "discrete": True},
        "agent_samples_per_frame": BENCHMARL_STEPS * BENCHMARL_SAMPLES * 3 / BENCHMARL_BATCH,
        "frames": args.frames,
        "seeds": args.seeds,
        "episodes": args.episodes,
        "results": {**previous.get("results", {}), **results},
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "vs_benchmarl.json").write_text(json.dumps(report, indent=1) + "\n")
    print(json.dumps(report))


if __name__ == "__main__":
    main()
