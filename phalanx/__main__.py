"""``python -m phalanx train|evaluate|report ...`` (same as the ``phalanx`` command)."""

from phalanx.cli import main

raise SystemExit(main())
