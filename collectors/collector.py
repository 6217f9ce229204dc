"""The torchrl collector over a batched Phalanx env."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import torch
from tensordict.nn import TensorDictModuleBase
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.envs import CatFrames, EnvBase
from torchrl.modules.utils import get_primers_from_module


def make_collector(
    *,
    env: EnvBase,
    policy: TensorDictModuleBase,
    frames_per_batch: int,
    total_frames: int,
    device: torch.device | str = "cpu",
    reset_at_each_iter: bool = False,
    workers: Sequence[Callable[[], EnvBase]] = (),
    backend: str = "local",
    ray_address: str | None = None,
) -> Collector | MultiSyncCollector:
    """A torchrl :class:`~torchrl.collectors.Collector` stepping ``env`` with ``policy``.

    ``frames_per_batch`` counts env batch elements: with ``env.batch_size = [B]`` each batch is
    ``[B, frames_per_batch // B]`` (T steps of every sub-env), with ``next`` entries and the
    groups nested as ``(group, key)`` ``[B, T, n, ...]``. Partial resets follow the root
    ``done``. The policy is trusted as given. A policy that carries state in the tensordict
    (a module with ``make_tensordict_primer()``, as the ``search`` assist,
    :class:`~phalanx.modules.assist.MemorySearch`) gets the env transforms it needs appended
    by the collector: :class:`~torchrl.envs.InitTracker` (``is_init``) and the module's
    :class:`~torchrl.envs.TensorDictPrimer`; other policies leave the env as it is.

    ``workers`` (env factories, two or more) collect in as many processes instead, each
    stepping its own env (``env`` then only sizes the batch: the workers' sub-envs add up to
    it) with a copy of ``policy``: a :class:`~torchrl.collectors.MultiSyncCollector` whose
    batches are the workers' concatenated along the sub-env dimension, ``[B, T]`` as above.
    Call ``update_policy_weights_()`` after each optimisation so the copies act with the
    learner's current networks and exploration rate.

    ``backend="ray"`` puts the workers on a Ray cluster instead (torchrl's
    :class:`~torchrl.collectors.distributed.RayCollector`, one remote
    :class:`~torchrl.collectors.Collector` per worker, one CPU each, synchronous: every batch
    holds one share from each, concatenated along the sub-env dimension as above), on the
    running cluster at ``ray_address`` (``"auto"``: the local node's) or, when it is ``None``, a
    Ray instance started on this machine. ``update_policy_weights_()`` then sends the weights.
    """
    num_envs = env.batch_size.numel() if env.batch_size else 1
    if frames_per_batch < num_envs or frames_per_batch % num_envs:
        raise ValueError(
            f"frames_per_batch must be a positive multiple of the env batch size {num_envs}, got "
            f"{frames_per_batch}."
        )
    options = {
        "frames_per_batch": frames_per_batch,
        "total_frames": total_frames,
        "device": device,
        "reset_at_each_iter": reset_at_each_iter,
        "auto_register_policy_transforms": _carries_state(policy),
        "trust_policy": True,
    }
    if backend == "ray" and workers:
        return ray_collector(list(workers), policy, ray_address=ray_address, **options)
    if len(workers) > 1:
        return MultiSyncCollector(list(workers), policy, cat_results=0, **options)
    return Collector(env, policy, **options)


def ray_collector(
    workers: list[Callable[[], EnvBase]],
    policy: TensorDictModuleBase,
    *,
    ray_address: str | None,
    frames_per_batch: int,
    total_frames: int,
    device: torch.device | str,
    **collector_options,
):
    """A synchronous :class:`~torchrl.collectors.distributed.RayCollector` over ``workers``
    whose batches are ``[B, T]`` like the local collectors' (torchrl stacks the workers' shares
    into ``[workers, B / workers, T]``)."""
    from torchrl.collectors.distributed import RayCollector

    class FlatRayCollector(RayCollector):
        def iterator(self):
            for batch in super().iterator():
                yield batch.flatten(0, 1) if batch.ndim == 3 else batch

    init = {"address": ray_address} if ray_address else {"num_cpus": len(workers) + 1}
    return FlatRayCollector(
        workers,
        policy,
        frames_per_batch=frames_per_batch,
        total_frames=total_frames,
        device=device,
        collector_class=Collector,
        collector_kwargs=[dict(collector_options) for _ in workers],
        num_collectors=len(workers),
        sync=True,
        ray_init_config={**init, "ignore_reinit_error": True},
        remote_configs={"num_cpus": 1, "num_gpus": 0},
        trust_policy=True,
    )


def _carries_state(policy) -> bool:
    """Whether a submodule of ``policy`` declares tensordict state (``make_tensordict_primer``)."""
    return hasattr(policy, "apply") and get_primers_from_module(policy, warn=False) is not None


def history_transform(*, groups: list[str], n_frames: int = 2) -> CatFrames:
    """A :class:`~torchrl.envs.CatFrames` that stacks the last ``n_frames`` views of every group
    along the channel dim (``o_t, o_{t-1}``: CTDT's and MAPF-DQN's two-frame input); append it to
    the env with ``TransformedEnv(env, history_transform(groups=list(env.group_map)))``."""
    if n_frames < 1:
        raise ValueError(f"n_frames must be a positive integer, got {n_frames}.")
    return CatFrames(
        N=n_frames,
        dim=-3,
        in_keys=[(group, "observation") for group in groups],
        reset_key="_reset",
    )
