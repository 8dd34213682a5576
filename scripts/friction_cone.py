#!/usr/bin/env python3
"""How much tangential force a MuJoCo foot contact holds: a loaded block on the walker's foot sphere.

A 40 kg block (the walker's total mass) on a sphere of the foot's radius and contact
parameters (solref, solimp, friction, condim 3, priority 1) with the matched options
(timestep, integrator, noslip, impratio; cone as given) rests on the floor, then a
horizontal force F = ratio m g pushes it for 0.5 s.  It *holds* at a ratio when its mean
horizontal speed over the last 0.2 s stays below 1 mm/s (a soft contact creeps a little
at any ratio).  The largest ratio that holds is found by bisection, per cone and friction
coefficient, and compared with the coefficient itself (an ideal Coulomb contact holds
up to ratio = mu).  The walking gaits need up to 0.45 along the step.

Usage: .venv/bin/python scripts/friction_cone.py [--friction 0.6 1 2] [--settings FILE]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

MASS = 40.0  # kg, the walker's total mass
HOLD_SPEED = 1e-3  # m/s: mean speed over the last 0.2 s below which the block holds


def _block_model(st, cone: str, mu: float):
    """A planar (x, z) block on one foot sphere of the settings' contact, cone and friction mu."""
    import mujoco

    spec = mujoco.MjSpec()
    spec.option.timestep = st.timestep
    spec.option.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{st.integrator.upper()}")
    spec.option.cone = getattr(mujoco.mjtCone, f"mjCONE_{cone.upper()}")
    spec.option.impratio = st.impratio
    spec.option.noslip_iterations = st.noslip_iterations
    floor = spec.worldbody.add_geom()
    floor.type = mujoco.mjtGeom.mjGEOM_PLANE
    floor.size = [1.0, 1.0, 0.1]
    body = spec.worldbody.add_body()
    body.pos = [0.0, 0.0, st.foot_radius]
    for axis in ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]):
        j = body.add_joint()
        j.type = mujoco.mjtJoint.mjJNT_SLIDE
        j.axis = axis
    foot = body.add_geom()
    foot.type = mujoco.mjtGeom.mjGEOM_SPHERE
    foot.size = [st.foot_radius, 0.0, 0.0]
    foot.mass = MASS
    foot.condim = 3
    foot.priority = 1
    foot.friction = [mu, 0.005, 0.0001]
    foot.solref = list(st.solref)
    foot.solimp = list(st.solimp)
    return spec.compile()


def holds(st, cone: str, mu: float, ratio: float, settle: float = 0.2, push: float = 0.5) -> bool:
    """Whether the loaded block holds a horizontal force ratio * m g (mean speed over the last 0.2 s < 1 mm/s)."""
    import mujoco
    import numpy as np

    m = _block_model(st, cone, mu)
    d = mujoco.MjData(m)
    n_settle, n_push = int(round(settle / m.opt.timestep)), int(round(push / m.opt.timestep))
    mujoco.mj_step(m, d, n_settle)
    x0 = float(d.qpos[0])
    d.qfrc_applied[0] = ratio * MASS * 9.81
    tail = int(round(0.2 / m.opt.timestep))
    mujoco.mj_step(m, d, n_push - tail)
    x1 = float(d.qpos[0])
    mujoco.mj_step(m, d, tail)
    speed = (float(d.qpos[0]) - x1) / (tail * m.opt.timestep)
    return bool(np.isfinite(d.qpos[0]) and abs(speed) < HOLD_SPEED and abs(float(d.qpos[0]) - x0) < 0.05)


def held_ratio(st, cone: str, mu: float, tol: float = 0.005) -> float:
    """The largest force ratio the contact holds (bisection between 0 and 1.5 mu)."""
    lo, hi = 0.0, 1.5 * mu
    if holds(st, cone, mu, hi):
        return hi
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if holds(st, cone, mu, mid) else (lo, mid)
    return lo


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--friction", type=float, nargs="+", default=[0.6, 1.0, 2.0], help="coefficients (default 0.6 1 2)")
    ap.add_argument("--settings", default=None, help="a MujocoSettings JSON file (default: the shipped MJCF's)")
    args = ap.parse_args(argv)
    if any(not mu > 0 for mu in args.friction):
        print("friction_cone: error: --friction values must be > 0", file=sys.stderr)
        return 2
    from walker_mj.exceptions import WalkerError
    from walker_mj.sim.mujoco_settings import MujocoSettings

    try:
        st = MujocoSettings.from_json(args.settings) if args.settings else MujocoSettings.from_mjcf()
    except (WalkerError, OSError, ValueError) as exc:
        print(f"friction_cone: error: {exc}", file=sys.stderr)
        return 2
    print(
        f"Contact: {st.text()}; a {MASS:g} kg block on one foot sphere, pushed for 0.5 s; it holds when its mean "
        f"speed over the last 0.2 s stays below {1e3 * HOLD_SPEED:g} mm/s.\n"
    )
    print("| cone | friction mu | largest force ratio held | held / mu |")
    print("|---|---|---|---|")
    for cone in ("pyramidal", "elliptic"):
        for mu in args.friction:
            r = held_ratio(st, cone, mu)
            print(f"| {cone} | {mu:g} | {r:.3f} | {r / mu:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
