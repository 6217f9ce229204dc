"""``checkpoint.pt``: everything a run needs to continue exactly where it stopped.

Contents: the resolved config (``config``), every group's learner state dict (``learners``:
networks, optimizers, replay memories, schedules, as each learner saves them), the iteration and
frame counters, the wall time so far, ``replay`` (False when the memories were left out:
``train.final_replay=false``), and the RNG states (torch, CUDA, numpy, Python, and the
``generator`` of every Phalanx env). Restoring them at an iteration boundary (collectors reset
the env at each iteration) makes a resumed CPU run reproduce the uninterrupted run's metrics.
"""

from __future__ import annotations

import errno
import inspect
import os
import pickle
import random
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torchrl.envs import EnvBase

from phalanx.algorithms.base import unwrapped

CHECKPOINT = "checkpoint.pt"
#: the trained groups' states (no replay) at the best periodic evaluation (``eval.select=best``)
BEST = "best.pt"


def rng_state(envs: dict[str, EnvBase]) -> dict[str, Any]:
    """The global RNG states and the state of each env's own ``generator``."""
    state = {
        "torch": torch.get_rng_state(),
        "numpy": np.random.get_state(),
        "python": random.getstate(),
        "envs": {
            name: env.generator.get_state()
            for name, env in envs.items()
            if isinstance(own_generator(env), torch.Generator)
        },
    }
    if torch.cuda.is_available():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def own_generator(env: EnvBase) -> Any:
    """The ``generator`` of the env below its transforms, looked up without ``__getattr__`` (a
    torchrl ``ParallelEnv`` forwards unknown attributes to its workers and raises once they
    stopped)."""
    return inspect.getattr_static(unwrapped(env), "generator", None)


def set_rng_state(state: dict[str, Any], envs: dict[str, EnvBase]) -> None:
    """Restore what :func:`rng_state` saved (envs missing from ``state`` are left alone)."""
    torch.set_rng_state(state["torch"].cpu())
    np.random.set_state(state["numpy"])
    random.setstate(state["python"])
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all([cuda_state.cpu() for cuda_state in state["cuda"]])
    for name, generator_state in state["envs"].items():
        if name in envs:
            envs[name].generator.set_state(generator_state.cpu())


#: free bytes below which a failed write is put down to a full disk
FULL_DISK_BYTES = 64 * 2**20


def save_checkpoint(path: Path, payload: dict[str, Any]) -> Path:
    """Write ``payload`` atomically (a crash mid-write leaves the previous checkpoint). A write
    that fails (a full disk: torch's writer reports it as a ``RuntimeError``) removes its
    partial file and raises one ``OSError`` naming the file, ``ENOSPC`` when the disk is full."""
    path = Path(path)
    tmp = path.with_suffix(".pt.tmp")
    try:
        torch.save(payload, tmp)
    except (RuntimeError, OSError) as error:
        full = getattr(error, "errno", None) == errno.ENOSPC
        full = full or shutil.disk_usage(tmp.parent).free < FULL_DISK_BYTES
        tmp.unlink(missing_ok=True)
        code = errno.ENOSPC if full else errno.EIO
        raise OSError(code, os.strerror(code), str(path)) from None
    tmp.replace(path)
    return path


def checkpoint_path(run_dir: str | Path) -> Path:
    """``<run_dir>/checkpoint.pt``; a missing directory or file is one clear ``ValueError``."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ValueError(f"run directory {str(run_dir)!r} does not exist.")
    path = run_dir / CHECKPOINT
    if not path.is_file():
        raise ValueError(
            f"run directory {str(run_dir)!r} has no {CHECKPOINT} (did the run start?)."
        )
    return path


def load_checkpoint(
    run_dir: str | Path, map_location: torch.device | str = "cpu"
) -> dict[str, Any]:
    """The checkpoint of ``run_dir`` with its tensors on ``map_location`` (the device of the
    run that continues or evaluates it); a truncated, empty or foreign file is one clear
    ``ValueError``."""
    return _read(checkpoint_path(run_dir), map_location)


def _read(path: Path, map_location: torch.device | str) -> dict[str, Any]:
    try:
        checkpoint = torch.load(path, map_location=map_location, weights_only=False)
    except (RuntimeError, EOFError, OSError, pickle.UnpicklingError, AttributeError) as error:
        raise ValueError(
            f"{path} is not a readable checkpoint ({type(error).__name__}); it may be "
            "truncated or come from elsewhere."
        ) from None
    if not isinstance(checkpoint, dict) or not {"learners", "frames"} <= set(checkpoint):
        raise ValueError(f"{path} is not a Phalanx checkpoint (no learners and frames in it).")
    return checkpoint


def load_best(run_dir: str | Path, map_location: torch.device | str = "cpu") -> dict | None:
    """``<run_dir>/best.pt`` (``learners``, and the selection's ``metric``, ``value``,
    ``iteration`` and ``frames``), or ``None`` when the run wrote none."""
    path = Path(run_dir) / BEST
    return _read(path, map_location) if path.is_file() else None


def selected_checkpoint(
    run_dir: str | Path, map_location: torch.device | str = "cpu", *, select: str | None = None
) -> dict[str, Any]:
    """The checkpoint of ``run_dir`` with the networks the run is judged by: with
    ``eval.select=best`` (the run's own, or ``select``) and a ``best.pt``, its learner states
    replace the last ones (the replay memories are then left out)."""
    checkpoint = load_checkpoint(run_dir, map_location)
    select = select or checkpoint.get("config", {}).get("eval", {}).get("select", "last")
    best = load_best(run_dir, map_location) if select == "best" else None
    if best is not None:
        checkpoint["learners"] = {**checkpoint["learners"], **best["learners"]}
    return checkpoint
