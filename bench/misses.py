"""Where the greedy bot's misses lie at the end of zero-shot episodes (prints JSON; not a test).

For each shape (40x40, one agent per landmark, 200 steps, 8 episodes in one batch) the bot plays
to the end; then the free cells (not wall, not under a committed agent) are split into
4-connected regions. A missed landmark in a region that still holds an uncommitted agent could
have been reached; one in a region without any was sealed off by the committed agents.

    python bench/misses.py --shapes spiral spiral2 letter_f letter_e [--reachable-only]
"""

from __future__ import annotations

import argparse
import json

import torch
from phalanx.envs.formation import FormationEnv
from phalanx.modules.greedy import GreedyFormationPolicy


def regions(free: torch.Tensor) -> torch.Tensor:
    """Labels ``[B, H, W]`` of the 4-connected regions of ``free`` (0 off the free cells)."""
    batch, height, width = free.shape
    labels = torch.arange(1, height * width + 1).view(1, height, width) * free
    while True:
        padded = torch.nn.functional.pad(labels, (1, 1, 1, 1))
        neighbours = [padded[:, :-2, 1:-1], padded[:, 2:, 1:-1], padded[:, 1:-1, :-2]]
        grown = torch.stack([*neighbours, padded[:, 1:-1, 2:], labels]).amax(0) * free
        if torch.equal(grown, labels):
            return labels
        labels = grown


def misses(shape: str, *, episodes: int, reachable_only: bool, seed: int) -> dict[str, float]:
    env = FormationEnv(
        num_envs=episodes, height=40, width=40, shape=shape, view_radius=3, max_steps=200, seed=seed
    )
    policy = GreedyFormationPolicy(
        group="team0", view_radius=3, reachable_only=reachable_only, seed=seed
    )
    tensordict = env.reset()
    for _ in range(env.max_steps):
        tensordict = env.step(policy(tensordict))["next"]
    committed = tensordict["team0", "committed"]
    cell = env.positions[..., 0] * env.width + env.positions[..., 1]
    covered = torch.zeros(episodes, env.height * env.width, dtype=torch.bool)
    covered.scatter_(1, cell, committed)
    free = ~covered.view(episodes, env.height, env.width) & ~env.walls
    labels = regions(free).view(episodes, -1)
    landmarks = torch.stack([env.landmark_maps(index)[0].flatten() for index in range(episodes)])
    missed = landmarks & ~covered
    agent_region = torch.where(committed, -1, labels.gather(1, cell))  # [B, n]
    region_has_agent = torch.zeros(episodes, env.height * env.width + 1, dtype=torch.bool)
    region_has_agent.scatter_(1, agent_region.clamp_min(0), ~committed)
    sealed = missed & ~region_has_agent.gather(1, labels)
    return {
        "coverage": round(float(tensordict["coverage"].mean()), 4),
        "missed": int(missed.sum()),
        "missed_sealed_off": int(sealed.sum()),
        "uncommitted_agents": int((~committed).sum()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--shapes", nargs="+", default=["spiral", "spiral2", "letter_f", "letter_e"]
    )
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--reachable-only", action="store_true")
    parser.add_argument("--seed", type=int, default=1000)
    args = parser.parse_args()
    torch.set_num_threads(1)
    result = {
        shape: misses(
            shape, episodes=args.episodes, reachable_only=args.reachable_only, seed=args.seed
        )
        for shape in args.shapes
    }
    print(json.dumps({"reachable_only": args.reachable_only, "shapes": result}))


if __name__ == "__main__":
    main()
