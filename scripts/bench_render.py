#!/usr/bin/env python
"""Frames per second of off-screen rendering at 640x480 (EGL; Mesa llvmpipe on a CPU-only machine).

Renders the seed walker's scene (its description's generated MJCF in models/scene.xml, load_scene) through the
tracking side camera with MuJoCo's default render features, with each costly feature
turned off alone, and with the choices of walker_mj.render.video.FAST (shadows,
reflections, multisampling and skybox off, a flat backdrop instead of the sky), and
prints the frames per second side by side.  Configurations are measured round-robin, several rounds,
and the best and median rounds are reported (the machine is shared).  Also times
the whole video pipeline (render + H.264 encode) with the chosen settings.

Usage: .venv/bin/python scripts/bench_render.py [--frames 40] [--rounds 3] [--width 640 --height 480]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from walker_mj.render.backend import ensure_backend  # noqa: E402  (before mujoco)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=40, help="frames per measurement (default 40)")
    ap.add_argument("--rounds", type=int, default=3, help="round-robin rounds (default 3)")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    args = ap.parse_args()

    backend = ensure_backend()
    import dataclasses

    import mujoco
    import numpy as np

    from walker_mj.model.planar import PlanarModel
    from walker_mj.render.video import FAST, RenderSettings, SceneRenderer, load_scene, render_qpos, write_video
    from walker_mj.robot.description import THREE_LINK, load_robot
    from walker_mj.model.floating import floating_qpos

    print(f"backend: MUJOCO_GL={backend.name}, renderer: {backend.renderer}")
    print(f"frame {args.width}x{args.height}, {args.frames} frames x {args.rounds} rounds per configuration")
    robot = load_robot(THREE_LINK)
    model, planar = load_scene(robot), PlanarModel(robot)
    # a walking-like pose sweep (the frames differ, as in a video)
    phase = np.linspace(0.0, 1.0, args.frames)
    qpos = np.array(
        [floating_qpos(planar, [0.2 - 0.4 * s, -0.4 + 0.8 * s, np.pi - 0.1], (0.3 * s, 0.0)) for s in phase]
    )

    default = RenderSettings.mujoco_defaults()
    no_sr = dataclasses.replace(default, shadows=False, reflections=False)
    configs = {
        "MuJoCo defaults (all on, 4x MSAA)": default,
        "  defaults, shadows off": dataclasses.replace(default, shadows=False),
        "  defaults, reflections off": dataclasses.replace(default, reflections=False),
        "  defaults, multisampling off": dataclasses.replace(default, offsamples=0),
        "  defaults, haze off": dataclasses.replace(default, haze=False),
        "shadows+reflections off, 4x MSAA": no_sr,
        "shadows+reflections off, 2x MSAA": dataclasses.replace(no_sr, offsamples=2),
        "shadows+reflections+MSAA off (skybox)": dataclasses.replace(no_sr, offsamples=0),
        "CHOSEN: also skybox off, flat backdrop": FAST,
        "  chosen without backdrop (black sky)": dataclasses.replace(FAST, backdrop=None),
    }
    data = mujoco.MjData(model)

    def measure(settings: RenderSettings) -> float:
        with SceneRenderer(model, args.width, args.height, settings) as rnd:
            data.qpos[:] = qpos[0]
            mujoco.mj_forward(model, data)
            rnd.frame(data)  # warm-up (shader compilation, texture upload)
            t0 = time.perf_counter()
            for qp in qpos:
                data.qpos[:] = qp
                mujoco.mj_forward(model, data)
                rnd.frame(data)
            return len(qpos) / (time.perf_counter() - t0)

    results = {name: [] for name in configs}
    for rnd_i in range(args.rounds):
        for name, settings in configs.items():
            results[name].append(measure(settings))
        print(f"round {rnd_i + 1}/{args.rounds} done", file=sys.stderr)

    base = float(np.median(results["MuJoCo defaults (all on, 4x MSAA)"]))
    print(f"\n{'configuration':42s} {'best fps':>9s} {'median fps':>11s} {'x defaults':>11s}")
    for name, vals in results.items():
        med = float(np.median(vals))
        print(f"{name:42s} {max(vals):9.1f} {med:11.1f} {med / base:11.2f}")

    # whole pipeline: render + H.264 encoding into an mp4, chosen settings
    n = 90
    seq = np.repeat(qpos, int(np.ceil(n / len(qpos))), axis=0)[:n]
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        write_video(
            Path(tmp) / "bench.mp4",
            render_qpos(model, seq, args.width, args.height, FAST, progress=False),
            30.0,
            (args.height, args.width),
        )
        wall = time.perf_counter() - t0
    print(f"\nvideo pipeline (render + encode, chosen settings): {n / wall:.1f} frames/s ({n} frames in {wall:.2f} s)")
    chosen = float(np.median(results["CHOSEN: also skybox off, flat backdrop"]))
    print(
        f"goal >= 100 fps at 640x480: chosen settings median {chosen:.1f} fps "
        f"({'met' if chosen >= 100 else 'NOT met'}; best {max(results['CHOSEN: also skybox off, flat backdrop']):.1f})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
