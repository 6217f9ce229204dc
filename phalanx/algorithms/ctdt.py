"""CTDT (thesis chapter 4): centralized training, decentralized testing.

Training: a joint per-team CNN over the stacked views (plus features with ``a_{t-1}`` and ids;
``o_{t-1}`` via the env's view history), with proportional prioritized replay (alpha = lambda,
eps = mu, importance weights); ``double_dqn``/``dueling`` pick any of the four DQN variants.
Test phase (section 4.4.2, :func:`decentralized_actor`): each agent copies the network, the last
layer is replaced by a fresh head, the body frozen and the head fine-tuned on the agent's own
view and id.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import torch
from tensordict.nn import TensorDictSequential
from torchrl.envs import EnvBase

from phalanx.algorithms.base import register
from phalanx.algorithms.dqn import DQNConfig, TeamQLearner
from phalanx.collectors.buffer import BufferConfig
from phalanx.modules.actor import make_q_actor
from phalanx.modules.ctdt import HeadFineTuner, decentralize

#: how the decentralized head is fitted (``algo.finetune``).
FINETUNE = ("lstsq", "adam")
#: what evaluations play (``algo.evaluate_with``).
EVALUATE_WITH = ("decentralized", "joint")


def decentralized_actor(
    learner: TeamQLearner,
    *,
    env: EnvBase,
    steps: int = 32,
    lr: float = 1e-3,
    solver: str = "lstsq",
    n_actions: int | None = None,
) -> TensorDictSequential:
    """Each agent's copy of ``learner``'s joint network, head fine-tuned on its own view and id.

    Copies the network (:func:`~phalanx.modules.decentralize`: fresh ``n_actions`` head, frozen
    body) and fits the head on ``steps`` minibatches of the learner's team memory (active
    agents only) with :class:`~phalanx.modules.HeadFineTuner`: ``solver="lstsq"`` the exact
    least-squares head over all of them, ``"adam"`` one Adam step at ``lr`` per minibatch.
    Returns a greedy policy for ``env``'s group, which may hold any number of agents (agent
    ``i`` takes slot ``i mod n_trained``).
    """
    if not isinstance(learner, TeamQLearner) or not learner.net.centralized:
        raise ValueError(
            "decentralized_actor needs a joint (centralized) learner, got "
            f"{type(learner).__name__}."
        )
    if steps > 0 and len(learner.buffer) == 0:
        raise ValueError(
            "ctdt's decentralized test phase fine-tunes each agent's head on the team's replay "
            "memory, and this one is empty (a run saved with train.final_replay=false); evaluate "
            "a run saved with its memory."
        )
    student = decentralize(learner.net, n_actions=n_actions)
    tuner = HeadFineTuner(student=student, teacher=learner.net, lr=lr)
    batches = (_team_batch(learner) for _ in range(steps))
    if solver == "lstsq" and steps > 0:
        tuner.solve(batches)
    else:
        for batch in batches:
            tuner.step(*batch)
    return make_q_actor(net=student, env=env, group=learner.group)


def _team_batch(learner: TeamQLearner) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    team = learner.buffer.sample().get(learner.group)
    return team.get("observation"), team.get("features"), team.get("mask")


class CTDTLearner(TeamQLearner):
    """The joint learner of CTDT; every evaluation plays its decentralized test phase
    (:func:`decentralized_actor`, fine-tuned anew on the memory), not the joint network
    (unless ``evaluate_with="joint"``, a diagnostic). The
    fine-tuning draws its minibatches with the memory's generator, which is restored after, so
    evaluating does not change the training run."""

    def eval_policy(self, env: EnvBase) -> TensorDictSequential:
        if self.config.evaluate_with == "joint":
            return super().eval_policy(env)
        state = self.generator.get_state()
        try:
            return self.config.test_phase(self, env=env)
        finally:
            self.generator.set_state(state)


@register
@dataclass
class CTDTConfig(DQNConfig):
    """CTDT (module docstring)."""

    name: ClassVar[str] = "ctdt"
    MODES: ClassVar[tuple[str, ...]] = ("joint",)
    joint_learner_class: ClassVar[type[TeamQLearner]] = CTDTLearner

    mode: str = "joint"
    trunk: str = "cnn"
    double_dqn: bool = True
    buffer: BufferConfig = field(default_factory=lambda: BufferConfig(kind="prioritized"))
    finetune: str = "lstsq"
    """How the decentralized head is fitted (section 4.4.2) on the team memory: ``lstsq``, the
    exact least-squares head over ``finetune_steps`` minibatches; ``adam``, one Adam step at
    ``finetune_lr`` per minibatch."""
    finetune_lr: float = 1e-3
    """Adam learning rate of ``finetune=adam``."""
    finetune_steps: int = 32
    """Minibatches of the team memory the head is fitted on."""
    evaluate_with: str = "decentralized"
    """What evaluations play: ``decentralized``, each agent's fine-tuned copy on its own view
    (the thesis's test phase, CTDT's result); ``joint``, the joint network on the team's views
    (the training-time policy: a diagnostic of what decentralizing costs, not CTDT's score)."""

    def _check(self) -> None:
        super()._check()
        if self.finetune not in FINETUNE:
            raise ValueError(f"ctdt finetune must be one of {FINETUNE}, got {self.finetune!r}.")
        if self.evaluate_with not in EVALUATE_WITH:
            raise ValueError(
                f"ctdt evaluate_with must be one of {EVALUATE_WITH}, got {self.evaluate_with!r}."
            )

    def test_phase(self, learner: TeamQLearner, *, env: EnvBase) -> TensorDictSequential:
        """The decentralized policy of section 4.4.2 for ``env`` (any team size):
        :func:`decentralized_actor`."""
        return decentralized_actor(
            learner,
            env=env,
            steps=self.finetune_steps,
            lr=self.finetune_lr,
            solver=self.finetune,
        )
