"""CTDT's decentralized test phase (thesis 4.4.2) for a trained joint learner."""

from __future__ import annotations

from phalanx.losses.learner import QLearner
from phalanx.modules.actor import make_q_actor
from phalanx.modules.ctdt import HeadFineTuner, decentralize
from tensordict.nn import TensorDictSequential
from torchrl.envs import EnvBase


def decentralized_actor(
    learner: QLearner,
    *,
    env: EnvBase,
    steps: int = 200,
    lr: float = 1e-3,
    n_actions: int | None = None,
) -> TensorDictSequential:
    """Each agent's copy of ``learner``'s joint network, head fine-tuned on its own view and id.

    Copies the network (:func:`~phalanx.modules.decentralize`: fresh ``n_actions`` head, frozen
    body), runs ``steps`` :class:`~phalanx.modules.HeadFineTuner` steps on minibatches of the
    learner's team memory (active agents only), and returns a greedy policy for ``env``'s
    group, which may hold any number of agents (agent ``i`` takes slot ``i mod n_trained``).
    """
    if learner.layout != "team" or not learner.net.centralized:
        raise ValueError(
            "decentralized_actor needs a joint (centralized) learner, got "
            f"layout={learner.layout!r}."
        )
    if steps > 0 and len(learner.buffer) == 0:
        raise ValueError("decentralized_actor fine-tunes on the learner's memory, which is empty.")
    student = decentralize(learner.net, n_actions=n_actions)
    tuner = HeadFineTuner(student=student, teacher=learner.net, lr=lr)
    for _ in range(steps):
        team = learner.buffer.sample().get(learner.group)
        tuner.step(team.get("observation"), team.get("features"), team.get("mask"))
    return make_q_actor(net=student, env=env, group=learner.group)
