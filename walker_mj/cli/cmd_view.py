"""``walker-mj view``: watch the MuJoCo walk in the interactive viewer (needs a display).

Opens :func:`mujoco.viewer.launch_passive` on the scene and runs the
controller-in-the-loop walk (:func:`walker_mj.sim.mujoco_sim.run_mujoco`),
synchronising the viewer once per control period and pacing the run to real
time (``--speed`` scales it).  Closing the window ends the run.
"""

from __future__ import annotations

import argparse
import sys
import time

from walker_mj.cli.common import add_gait_argument, pos_float, resolve_gait, step_count
from walker_mj.control.gains import DEFAULT_GAINS, Gains
from walker_mj.exceptions import WalkerError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``view`` sub-command."""
    p = sub.add_parser("view", help="watch the MuJoCo walk in the interactive viewer (needs a display)")
    add_gait_argument(p)
    p.add_argument("--steps", type=step_count, default=20, help="number of steps (default 20)")
    p.add_argument(
        "--kp",
        type=pos_float,
        default=DEFAULT_GAINS.kp,
        help=f"proportional gain [1/s^2] (default {DEFAULT_GAINS.kp:g})",
    )
    p.add_argument(
        "--kd", type=pos_float, default=DEFAULT_GAINS.kd, help=f"derivative gain [1/s] (default {DEFAULT_GAINS.kd:g})"
    )
    p.add_argument("--speed", type=pos_float, default=1.0, help="playback speed relative to real time (default 1)")
    p.set_defaults(func=run)


class _ViewerHook:
    """Per-control-period hook: sync the viewer, pace to real time, stop when the window closes."""

    def __init__(self, viewer, speed: float) -> None:
        self.viewer, self.speed = viewer, float(speed)
        self.t_wall0: float | None = None

    def __call__(self, walker, n_done: int, s: float) -> None:
        if not self.viewer.is_running():
            raise KeyboardInterrupt
        self.viewer.sync()
        now = time.perf_counter()
        if self.t_wall0 is None:
            self.t_wall0 = now - walker.data.time / self.speed
        lag = walker.data.time / self.speed - (now - self.t_wall0)
        if lag > 0:
            time.sleep(lag)


def run(args: argparse.Namespace) -> int:
    """Execute ``view``."""
    gait = resolve_gait(args.gait)  # validate the input before anything else
    from walker_mj.util.display import require_display

    require_display()  # one line, not GLFW's own warning, when the display cannot be opened
    import mujoco.viewer

    from walker_mj.sim.mujoco_model import MujocoWalker
    from walker_mj.sim.mujoco_sim import MujocoOptions, run_mujoco

    walker = MujocoWalker(gait.params)
    ctrl = gait.controller(Gains(args.kp, args.kd))
    q0, dq0 = gait.post_impact_state()
    try:
        viewer = mujoco.viewer.launch_passive(walker.model, walker.data)
    except Exception as exc:  # no GL context, no display server, ...
        raise WalkerError(f"cannot open the MuJoCo viewer: {exc}") from None
    with viewer:
        cam = viewer.cam
        cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        cam.fixedcamid = mujoco.mj_name2id(walker.model, mujoco.mjtObj.mjOBJ_CAMERA, "side")
        try:
            result = run_mujoco(
                walker,
                ctrl,
                q0,
                dq0,
                args.steps,
                MujocoOptions(record_traj=False),
                progress=lambda line: print(line, file=sys.stderr),
                hook=_ViewerHook(viewer, args.speed),
            )
        except KeyboardInterrupt:
            print("viewer closed", file=sys.stderr)
            return 0
    print(f"status: {result.status}" + (f" ({result.message})" if result.message else ""), file=sys.stderr)
    return 0 if result.status == "ok" else 1
