"""Learner throughput: optimizer steps/s and agent transitions/s of one team (prints JSON).

    OMP_NUM_THREADS=1 python bench/learner_throughput.py --algo mapf_dqn --agents 50

FormationEnv 24x24, view radius 3 (7x7 views), MLP 2x256 (the algo's defaults), 4 sub-envs.
Measures: collection (env + policy, agent steps/s), ``extend`` (agent transitions/s into the
replay memory) and ``update`` (optimizer steps/s; agent transitions trained per second =
steps/s x batch, x n_agents for per-agent and joint nets).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import torch
from phalanx.collectors import make_collector
from phalanx.envs.formation import FormationEnv

from phalanx.algorithms import ALGOS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", default="mapf_dqn", choices=sorted(ALGOS))
    parser.add_argument("--agents", type=int, default=50)
    parser.add_argument("--batch", type=int, default=128)
    parser.add_argument("--updates", type=int, default=10)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    env = FormationEnv(
        num_envs=4, height=24, width=24, n_agents=args.agents, view_radius=3, max_steps=50, seed=0
    )
    config = ALGOS[args.algo](learning_starts=1)
    config.buffer = dataclasses.replace(config.buffer, capacity=100_000, batch_size=args.batch)
    learner = config.build(env=env, group="team0", seed=0)
    frames, iterations = 100, 6
    collector = make_collector(
        env=env,
        policy=learner.policy(explore=True),
        frames_per_batch=frames,
        total_frames=frames * iterations,
    )
    batches, collect_s, extend_s, stored = iter(collector), 0.0, 0.0, 0
    for _ in range(iterations):
        start = time.perf_counter()
        batch = next(batches)
        collect_s += time.perf_counter() - start
        start, before = time.perf_counter(), len(learner.buffer)
        learner.extend(batch)
        extend_s += time.perf_counter() - start
        stored += len(learner.buffer) - before
    collector.shutdown()
    learner.update(frames * iterations)
    start = time.perf_counter()
    for _ in range(args.updates):
        learner._optimizer_step()
    update_s = (time.perf_counter() - start) / args.updates
    # agent memories hold one agent per row, team memories (joint nets) n agents per row;
    # per-agent nets train one minibatch per agent
    agents_per_row = 1 if learner.layout == "agent" else args.agents
    per_row = 1 if learner.layout == "agent" and learner.net.share_params else args.agents
    print(
        json.dumps(
            {
                "algo": args.algo,
                "n_agents": args.agents,
                "view": list(env.full_observation_spec["team0", "observation"].shape[-3:]),
                "batch": args.batch,
                "threads": args.threads,
                "collect_agent_steps_per_s": round(frames * iterations * args.agents / collect_s),
                "extend_agent_transitions_per_s": round(stored * agents_per_row / extend_s),
                "updates_per_s": round(1 / update_s, 2),
                "agent_transitions_trained_per_s": round(args.batch * per_row / update_s),
            }
        )
    )


if __name__ == "__main__":
    main()
