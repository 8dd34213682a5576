#!/usr/bin/env python3
"""Walk a gait in MuJoCo with the HZD controller in the loop (thin wrapper).

Same as ``walker-mj simulate --engine mujoco [ARGS]``, e.g.::

    .venv/bin/python scripts/simulate_mujoco.py --steps 100 --json out/mujoco.json
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

from walker_mj.cli.main import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(["simulate", "--engine", "mujoco", *sys.argv[1:]]))
