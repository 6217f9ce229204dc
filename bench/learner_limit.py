"""How near the hardware's limit is the learner? Phalanx's optimizer step (sampling, the torchrl
loss, the gradient step, the target and priority updates) next to a bare torch loop doing the
same forward and backward pass on the same network and minibatch, in one run, for several team
sizes and grids (prints one JSON line per setting).

    python bench/learner_limit.py                                   # mapf_dqn, 30..700 agents
    python bench/learner_limit.py --algo ddqn --agents 30 300 --grids 40 --steps 20
    python bench/learner_limit.py --agents 30 -- algo.buffer.batch_size=64 algo.updates_per_batch=16

``agent_samples_per_s`` counts agent transitions through optimizer steps per second;
``us_per_agent_sample`` is its inverse; ``of_limit`` is Phalanx's rate over the bare loop's.
``gflop_per_update`` is the arithmetic of one Phalanx optimizer step (torch's flop counter:
matrix products and convolutions, forward and backward), ``gflops`` the rate it runs at, and
``peak_gflops`` what one large square matrix product reaches on the same threads in the same
run: ``of_peak`` says how much faster the CPU could do the same arithmetic at best.
``replay_bytes_per_transition`` is what one stored agent transition takes in the replay
memory, and ``replay_gb_at_1m`` the memory the thesis's 1,000,000 transitions would take.
The networks and minibatch sizes are the quick preset's (``experiment=quick`` with the
setting's grid and landmark count, one agent per landmark).
"""

from __future__ import annotations

import argparse
import json
import time

import torch
import torch.nn.functional as F
from omegaconf import OmegaConf
from torch.utils._python_dispatch import TorchDispatchMode
from torch.utils.flop_counter import flop_registry

from phalanx.config import compose


def build(algo: str, agents: int, grid: int, overrides: list[str] = ()):
    """The quick preset's learner for ``agents`` agents on a ``grid`` square, its memory filled
    by random play."""
    cfg = compose(
        [
            f"algo={algo}",
            "experiment=quick",
            f"env.height={grid}",
            f"env.width={grid}",
            f"env.n_landmarks={agents}",
            "eval.zero_shot=[]",
            *overrides,
        ]
    )
    env = OmegaConf.to_object(cfg.env).build(num_envs=2, device="cpu", seed=0)
    learner = OmegaConf.to_object(cfg.algo).build(env=env, group="team0")
    learner.extend(env.rollout(cfg.env.max_steps, learner.policy(explore=True)))
    return learner


def phalanx_rate(learner, steps: int) -> float:
    """Agent transitions per second through Phalanx's own optimizer step."""
    for _ in range(2):
        learner._optimizer_step()
    start = time.perf_counter()
    for _ in range(steps):
        learner._optimizer_step()
    return steps * learner.agent_samples_per_update / (time.perf_counter() - start)


class FlopCount(TorchDispatchMode):
    """Adds up the operations of every matrix product and convolution dispatched inside it
    (torch's own per-operator formulas; ``FlopCounterMode`` itself cannot follow the
    tensordict modules)."""

    def __init__(self) -> None:
        super().__init__()
        self.total = 0

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        out = func(*args, **(kwargs or {}))
        count = flop_registry.get(func._overloadpacket)
        if count is not None:
            self.total += count(*args, **(kwargs or {}), out_val=out)
        return out


def flops_per_update(learner) -> int:
    """Floating-point operations of one Phalanx optimizer step (matrix products and
    convolutions, forward and backward)."""
    with FlopCount() as counter:
        learner._optimizer_step()
    return counter.total


def replay_bytes_per_transition(learner) -> float:
    """Bytes one stored transition takes in the learner's replay memory (its storage is
    allocated for the whole capacity on the first write)."""
    storage = learner.buffer.storage
    return storage._storage.bytes() / storage.max_size


def peak_gflops(size: int = 1024, steps: int = 20) -> float:
    """What one large square matrix product reaches: the practical arithmetic peak."""
    a, b = torch.randn(size, size), torch.randn(size, size)
    for _ in range(3):
        a @ b
    start = time.perf_counter()
    for _ in range(steps):
        a @ b
    return steps * 2 * size**3 / (time.perf_counter() - start) / 1e9


def bare_rate(learner, steps: int) -> float:
    """The same network and minibatch in a plain loop: Q of the taken actions against a
    one-step target, Huber loss, backward, Adam."""
    sample = learner._sample()
    net = learner.net
    optimizer = torch.optim.Adam(net.parameters(), lr=1e-4)
    view, features = sample.get("observation"), sample.get("features")
    next_view, next_features = sample.get(("next", "observation")), sample.get(("next", "features"))
    action = sample.get("action").unsqueeze(-1)
    reward = sample.get(("next", "reward")).squeeze(-1)

    def step() -> None:
        with torch.no_grad():
            target = reward + 0.99 * net(next_view, next_features).amax(-1)
        taken = net(view, features).gather(-1, action).squeeze(-1)
        loss = F.smooth_l1_loss(taken, target)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    for _ in range(2):
        step()
    start = time.perf_counter()
    for _ in range(steps):
        step()
    return steps * learner.agent_samples_per_update / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", default="mapf_dqn")
    parser.add_argument("--agents", nargs="+", type=int, default=[30, 100, 300, 700])
    parser.add_argument("--grids", nargs="+", type=int, default=[40])
    parser.add_argument("--steps", type=int, default=20, help="timed optimizer steps")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. a minibatch size")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    for grid in args.grids:
        for agents in args.agents:
            if agents > grid * grid // 4:
                continue  # a pattern of that many landmarks does not fit the grid
            learner = build(args.algo, agents, grid, args.overrides)
            ours, bare = phalanx_rate(learner, args.steps), bare_rate(learner, args.steps)
            flops, peak = flops_per_update(learner), peak_gflops()
            gflops = flops * ours / learner.agent_samples_per_update / 1e9
            replay = replay_bytes_per_transition(learner)
            result = {
                "algo": args.algo,
                "grid": grid,
                "agents": agents,
                "agent_samples_per_update": learner.agent_samples_per_update,
                "agent_samples_per_s": round(ours),
                "bare_agent_samples_per_s": round(bare),
                "of_limit": round(ours / bare, 3),
                "us_per_agent_sample": round(1e6 / ours, 3),
                "gflop_per_update": round(flops / 1e9, 4),
                "gflops": round(gflops, 2),
                "peak_gflops": round(peak, 2),
                "of_peak": round(gflops / peak, 3),
                "replay_bytes_per_transition": round(replay, 1),
                "replay_gb_at_1m": round(replay * 1e6 / 1e9, 3),
                "threads": torch.get_num_threads(),
                **({"overrides": args.overrides} if args.overrides else {}),
            }
            print(json.dumps(result), flush=True)


if __name__ == "__main__":
    main()
