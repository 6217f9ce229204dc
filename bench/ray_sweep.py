"""A sweep on a Ray cluster, end to end on this machine: starts its own one-node cluster
(``ray start --head``, token authentication with a token made for it), runs a two-job sweep of
tiny formation runs with ``hydra/launcher=ray_cluster``, checks each job's outputs, stops the
cluster and prints JSON.

Needs ``ray[default]`` and ``hydra-ray-launcher`` (``pip install -e ".[ray]"``, best in an
environment of its own: the plugin pins ``cloudpickle<3``, which joblib's ``local`` launcher
does not accept).

    python bench/ray_sweep.py
    python bench/ray_sweep.py --cpus 4 --set algo=ddqn,centralized,maddpg
"""

from __future__ import annotations

import argparse
import json
import os
import secrets
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: two jobs of 32 frames on a 7x7 formation (3 agents).
TINY = [
    "env=formation",
    "env.height=7",
    "env.width=7",
    "env.n_landmarks=3",
    "env.view_radius=1",
    "env.max_steps=8",
    "collector.num_envs=2",
    "train.total_frames=32",
    "train.progress=false",
    "eval.every=0",
    "eval.episodes=2",
    "eval.final_episodes=2",
    "eval.gif=false",
    "eval.zero_shot=[]",
    "algo.learning_starts=4",
    "algo.updates_per_batch=1",
    "algo.buffer.capacity=200",
    "algo.buffer.batch_size=8",
]


def ray_command() -> str:
    ray = shutil.which("ray", path=str(Path(sys.executable).parent)) or shutil.which("ray")
    if ray is None:
        sys.exit('ray is not installed here: pip install -e ".[ray]" (see docs/sweeps.md).')
    return ray


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cpus", type=int, default=2, help="CPUs the head node offers")
    parser.add_argument("--set", nargs="*", default=["algo=ddqn,centralized"], metavar="KEY=VALUE")
    args = parser.parse_args()
    ray = ray_command()
    env = {**os.environ, "RAY_AUTH_TOKEN": secrets.token_hex(32)}
    start = [ray, "start", "--head", f"--num-cpus={args.cpus}", "--include-dashboard=false"]
    subprocess.run([*start, "--disable-usage-stats"], env=env, check=True, capture_output=True)
    try:
        with tempfile.TemporaryDirectory() as root:
            sweep_dir = Path(root) / "sweep"
            sweep = [
                sys.executable, "-m", "phalanx", "train", "-m", "hydra/launcher=ray_cluster",
                *TINY, *args.set, f"hydra.sweep.dir={sweep_dir}",
            ]  # fmt: skip
            started = time.perf_counter()
            done = subprocess.run(sweep, env=env, capture_output=True, text=True)
            seconds = time.perf_counter() - started
            jobs = sorted(path.parent for path in sweep_dir.glob("*/summary.json"))
            summaries = [json.loads((job / "summary.json").read_text()) for job in jobs]
            launchers = [(job / ".hydra" / "hydra.yaml").read_text() for job in jobs]
            result = {
                "command": " ".join(["phalanx", *sweep[3:-1]]),
                "exit_code": done.returncode,
                "jobs": [{"algo": s["algo"], "frames": s["frames"]} for s in summaries],
                "ran_on_ray": all("RayLauncher" in launcher for launcher in launchers),
                "seconds": round(seconds, 1),
            }
            if done.returncode:
                result["stderr_tail"] = done.stderr[-2000:]
    finally:
        subprocess.run([ray, "stop", "--force"], env=env, capture_output=True)
    print(json.dumps(result))
    sys.exit(0 if done.returncode == 0 and result["jobs"] and result["ran_on_ray"] else 1)


if __name__ == "__main__":
    main()
