"""Grid worlds as batched TorchRL environments, wrappers for external MARL envs, rendering.

- :class:`FormationEnv` (thesis chapter 5) and :class:`BattleEnv` (chapters 3-4) are
  ``EnvBase`` subclasses, vectorized over sub-environments and agents.
- :func:`make_magent2_battle`, :func:`make_vmas` and :func:`make_pettingzoo` bring external
  envs to the same keys, so the same learners run on them.
- :func:`formation_parallel_env` / :func:`battle_parallel_env` expose ours as PettingZoo
  ``ParallelEnv`` s.
"""

from phalanx.envs.battle import BattleEnv, BattleRewards
from phalanx.envs.formation import FormationEnv
from phalanx.envs.pettingzoo_api import (
    GridParallelEnv,
    battle_parallel_env,
    formation_parallel_env,
    to_parallel_env,
)
from phalanx.envs.render import draw_grid, record_rollout, save_gif
from phalanx.envs.shapes import load_shape, named_shape
from phalanx.envs.wrappers import make_magent2_battle, make_pettingzoo, make_vmas

__all__ = [
    "BattleEnv",
    "BattleRewards",
    "FormationEnv",
    "GridParallelEnv",
    "battle_parallel_env",
    "draw_grid",
    "formation_parallel_env",
    "load_shape",
    "make_magent2_battle",
    "make_pettingzoo",
    "make_vmas",
    "named_shape",
    "record_rollout",
    "save_gif",
    "to_parallel_env",
]
