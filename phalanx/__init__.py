"""Phalanx: large teams of grid agents learning groups and patterns with deep Q-learning.

The distribution maps the top-level folders ``envs/``, ``modules/``, ``collectors/``,
``losses/`` and ``configs/`` to ``phalanx.envs`` and so on. When Python runs from the
repository root, this folder shadows the installed package; extending ``__path__`` with the
repository root lets ``phalanx.envs`` resolve to ``<root>/envs`` in that case too.
"""

from __future__ import annotations

import os

_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if not os.path.isdir(os.path.join(os.path.dirname(__file__), "envs")) and os.path.isfile(
    os.path.join(_ROOT, "envs", "__init__.py")
):
    __path__.append(_ROOT)  # type: ignore[name-defined]

__version__ = "0.1.0"
