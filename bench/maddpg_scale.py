"""How discrete MADDPG's central critic grows with the team (prints one JSON line per size).

    OMP_NUM_THREADS=1 python bench/maddpg_scale.py --agents 10 50 100 200 400 700

For each team size ``n`` (a fresh process each, so peak memory is that size's own): FormationEnv
with one sub-env, view radius 3 and the two-frame history (the thesis's input), on a square grid
of about ``8 n`` cells; the ``maddpg`` defaults (per-agent MLP actors 2x256, CNN critic 2x32
channels + 2x256; ``--shared-actor``: one actor for all agents, to see the critic's own
growth) and minibatches of ``--batch`` team transitions. Reports parameters of the
critic and of all actors, bytes per stored team transition, seconds per optimizer step and the
process's peak resident memory after ``--updates`` steps (``peak_rss_mb``; ``idle_rss_mb`` is
the same process before the first step, after collecting).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import resource
import subprocess
import sys
import time

import torch
from phalanx.collectors import make_collector
from phalanx.envs.formation import FormationEnv

from phalanx.algorithms import MADDPGConfig


def rss_mb() -> float:
    """Peak resident memory of this process so far (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def parameters(module: torch.nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


def measure(n_agents: int, batch: int, updates: int, critic_trunk: str, shared_actor: bool) -> dict:
    side = max(24, math.ceil(math.sqrt(8 * n_agents)))
    env = FormationEnv(
        num_envs=1,
        height=side,
        width=side,
        n_agents=n_agents,
        n_landmarks=n_agents,
        view_radius=3,
        max_steps=50,
        history=True,
        seed=0,
    )
    config = MADDPGConfig(
        learning_starts=1,
        updates_per_batch=0,
        critic_trunk=critic_trunk,
        share_actor_params=shared_actor,
    )
    config.buffer = dataclasses.replace(config.buffer, capacity=64, batch_size=batch)
    learner = config.build(env=env, group="team0", seed=0)
    collector = make_collector(
        env=env, policy=learner.policy(explore=True), frames_per_batch=16, total_frames=16
    )
    for collected in collector:
        learner.extend(collected)
    collector.shutdown()
    stored = learner.buffer.storage[: len(learner.buffer)]
    idle = rss_mb()
    learner.updates_per_batch = 1
    start = time.perf_counter()
    for _ in range(updates):
        learner.update(16)
    seconds = (time.perf_counter() - start) / updates
    return {
        "n_agents": n_agents,
        "grid": side,
        "critic_trunk": critic_trunk,
        "shared_actor": shared_actor,
        "critic_params": parameters(learner.critic),
        "actor_params": parameters(learner.actor),
        "bytes_per_team_transition": int(stored.bytes() / len(stored)),
        "batch": batch,
        "seconds_per_update": round(seconds, 4),
        "idle_rss_mb": round(idle),
        "peak_rss_mb": round(rss_mb()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agents", type=int, nargs="+", default=[10, 50, 100, 200])
    parser.add_argument("--batch", type=int, default=128)
    parser.add_argument("--updates", type=int, default=3)
    parser.add_argument("--critic-trunk", default="cnn", choices=["cnn", "mlp"])
    parser.add_argument("--shared-actor", action="store_true", help="one actor for all agents")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--one", action="store_true", help="measure one size in this process")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    if args.one:
        row = measure(
            args.agents[0], args.batch, args.updates, args.critic_trunk, args.shared_actor
        )
        print(json.dumps(row), flush=True)
        return
    for n_agents in args.agents:
        command = [sys.executable, __file__, "--one", "--agents", str(n_agents)]
        command += ["--batch", str(args.batch), "--updates", str(args.updates)]
        command += ["--critic-trunk", args.critic_trunk, "--threads", str(args.threads)]
        command += ["--shared-actor"] if args.shared_actor else []
        done = subprocess.run(command, capture_output=True, text=True)
        lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
        if done.returncode or not lines:
            error = done.stderr.strip().splitlines()[-1:] or [f"exit code {done.returncode}"]
            print(json.dumps({"n_agents": n_agents, "error": error[0]}), flush=True)
            continue
        print(lines[-1], flush=True)


if __name__ == "__main__":
    main()
