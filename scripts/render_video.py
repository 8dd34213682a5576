#!/usr/bin/env python
"""Render a walk to an mp4 off-screen: a thin wrapper of ``walker-mj render``.

Same arguments, for example::

    .venv/bin/python scripts/render_video.py --ghost --steps 6 --out videos/walk.mp4
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from walker_mj.cli.main import main  # noqa: E402  (render chooses the GL backend before mujoco is imported)

if __name__ == "__main__":
    sys.exit(main(["render", *sys.argv[1:]]))
