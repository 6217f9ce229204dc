"""Learner throughput: optimizer steps/s and agent transitions/s of one team (prints JSON).

    OMP_NUM_THREADS=1 python bench/learner_throughput.py --algo mapf_dqn --agents 50
    OMP_NUM_THREADS=1 python bench/learner_throughput.py --agents 30 --batch 32 --history \
        --variant gru128:recurrent=true,sequence_length=10,burn_in=2,\
    hidden_sizes=[128,256],batch=4,history=false     # (one argument, no spaces)

FormationEnv 24x24, view radius 3 (7x7 views), the algo's network (MLP 2x256 by default), 4
sub-envs, episodes of ``--steps`` steps, one episode per sub-env and collector batch.
Measures: collection (env + policy, agent steps/s), ``extend`` (agent transitions/s into the
replay memory) and ``update`` (optimizer steps/s; agent transitions trained per second: what
an update draws, ``agent_samples_per_update``, per second). Each ``--variant NAME:KEY=VALUE,..``
(algo config fields, ``batch`` for the minibatch, ``history`` for the views; values read as
YAML) is measured in the same
run after the base config, one JSON line each, so their ratios share the machine's load.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import torch
import yaml
from phalanx.collectors import history_transform, make_collector
from phalanx.envs.formation import FormationEnv
from tensordict.nn import TensorDictSequential
from torchrl.envs import TransformedEnv

from phalanx.algorithms import ALGOS


def parse_variant(text: str) -> tuple[str, dict]:
    """``NAME:KEY=VALUE,KEY=VALUE`` (a list value may hold commas inside brackets)."""
    name, _, body = text.partition(":")
    options, depth, part = {}, 0, ""
    for char in body + ",":
        depth += (char == "[") - (char == "]")
        if char == "," and depth == 0:
            if part:
                key, _, value = part.partition("=")
                options[key] = yaml.safe_load(value)
            part = ""
        else:
            part += char
    return name, options


def measure(args, name: str, options: dict) -> dict:
    env = FormationEnv(
        num_envs=4,
        height=24,
        width=24,
        n_agents=args.agents,
        view_radius=3,
        max_steps=args.steps,
        seed=0,
    )
    options = dict(options)
    batch, history = options.pop("batch", args.batch), options.pop("history", args.history)
    if history:
        env = TransformedEnv(env, history_transform(groups=["team0"]))
    config = dataclasses.replace(ALGOS[args.algo](learning_starts=1), **options)
    config.buffer = dataclasses.replace(config.buffer, capacity=100_000, batch_size=batch)
    learner = config.build(env=env, group="team0", seed=0)
    frames, iterations = 4 * args.steps, 4
    collector = make_collector(
        env=env,
        policy=TensorDictSequential(learner.policy(explore=True)),
        frames_per_batch=frames,
        total_frames=frames * iterations,
    )
    batches, collect_s, extend_s = iter(collector), 0.0, 0.0
    for _ in range(iterations):
        start = time.perf_counter()
        collected = next(batches)
        collect_s += time.perf_counter() - start
        start = time.perf_counter()
        learner.extend(collected)
        extend_s += time.perf_counter() - start
    collector.shutdown()
    learner.update(frames * iterations)
    start = time.perf_counter()
    for _ in range(args.updates):
        learner._optimizer_step()
    update_s = (time.perf_counter() - start) / args.updates
    agent_steps = frames * iterations * args.agents
    return {
        "variant": name,
        "algo": args.algo,
        "options": options,
        "n_agents": args.agents,
        "view": list(env.full_observation_spec["team0", "observation"].shape[-3:]),
        "batch": batch,
        "threads": args.threads,
        "collect_agent_steps_per_s": round(agent_steps / collect_s),
        "extend_agent_steps_per_s": round(agent_steps / extend_s),
        "updates_per_s": round(1 / update_s, 2),
        "ms_per_update": round(1000 * update_s, 1),
        "agent_samples_per_update": learner.agent_samples_per_update,
        "agent_transitions_trained_per_s": round(learner.agent_samples_per_update / update_s),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", default="mapf_dqn", choices=sorted(ALGOS))
    parser.add_argument("--agents", type=int, default=50)
    parser.add_argument("--batch", type=int, default=128)
    parser.add_argument("--updates", type=int, default=10)
    parser.add_argument("--steps", type=int, default=50, help="episode length")
    parser.add_argument("--history", action="store_true", help="two-frame views")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--variant", action="append", default=[], help="NAME:KEY=VALUE,...")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    for name, options in [("base", {}), *map(parse_variant, args.variant)]:
        print(json.dumps(measure(args, name, options)), flush=True)


if __name__ == "__main__":
    main()
