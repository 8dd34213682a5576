#!/usr/bin/env python
"""Regenerate the golden frame tests/data/golden_home_160x120.png.

The home keyframe of the seed's walker's scene (its description three_link.json's generated MJCF in
models/scene.xml, walker_mj.render.video.load_scene), seen through the
tracking side camera at 160x120 with the video render settings
(walker_mj.render.video.FAST).  tests/test_render.py compares a fresh render with
it by RMS error, so an accidental change of the scene, camera, colours or render
settings shows up.  Regenerate (and commit) only after an intended change.

Usage: .venv/bin/python scripts/make_golden_frame.py [--out tests/data/golden_home_160x120.png]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from walker_mj.render.backend import ensure_backend  # noqa: E402  (before mujoco)

GOLDEN = ROOT / "tests" / "data" / "golden_home_160x120.png"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(GOLDEN), help=f"output PNG (default {GOLDEN.relative_to(ROOT)})")
    args = ap.parse_args()
    backend = ensure_backend()
    from walker_mj.render.video import load_scene, render_keyframe, write_image

    frame = render_keyframe(load_scene(), "home", 160, 120)
    write_image(args.out, frame)
    print(f"wrote {args.out} ({frame.shape[1]}x{frame.shape[0]}, MUJOCO_GL={backend.name}, {backend.renderer})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
