"""``walker-mj view``: watch the MuJoCo walk in the interactive viewer (needs a display).

The registered ``mujoco`` engine walks the gait of any robot (``--robot``) under :class:`ViewerHook`, which shows
each control period and paces the run to real time (``--speed`` scales it); closing the window ends the run.
"""

from __future__ import annotations

import argparse
import sys
import time

from walker_mj import engines
from walker_mj.cli.common import (
    add_gain_arguments,
    add_gait_argument,
    gains_from,
    pos_float,
    resolve_robot_gait,
    step_count,
)
from walker_mj.gait.gains import DEFAULT_GAINS, Gains
from walker_mj.exceptions import WalkerError
from walker_mj.walk.outcome import exit_code
from walker_mj.walk.rules import WalkOptions


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``view`` sub-command."""
    p = sub.add_parser("view", help="watch the MuJoCo walk in the interactive viewer (needs a display)")
    add_gait_argument(p)
    p.add_argument("--steps", type=step_count, default=20, help="number of steps (default 20)")
    add_gain_arguments(p, lambda k: f"the gait's, {getattr(DEFAULT_GAINS, k):g} for a three-link gait")
    p.add_argument("--speed", type=pos_float, default=1.0, help="playback speed relative to real time (default 1)")
    p.set_defaults(func=run)


class ViewerHook:
    """Per-control-period hook: open the viewer on the walk's model and data at the first period (``launch(model,
    data)``, default :func:`mujoco.viewer.launch_passive`), then sync it, pace to real time, and stop the walk
    (KeyboardInterrupt) when the window closes; :meth:`close` closes it."""

    def __init__(self, speed: float, launch=None) -> None:
        self.speed, self.launch = float(speed), launch
        self.viewer = None
        self.t_wall0: float | None = None

    def open(self, walker) -> None:
        import mujoco  # the viewer is MuJoCo's (imported once the display is known to open)
        import mujoco.viewer

        launch = self.launch or mujoco.viewer.launch_passive
        try:
            self.viewer = launch(walker.model, walker.data)
        except Exception as exc:  # no GL context, no display server, ...
            raise WalkerError(f"cannot open the MuJoCo viewer: {exc}") from None
        cam = mujoco.mj_name2id(walker.model, mujoco.mjtObj.mjOBJ_CAMERA, "side")
        if cam >= 0 and hasattr(self.viewer, "cam"):
            self.viewer.cam.type, self.viewer.cam.fixedcamid = mujoco.mjtCamera.mjCAMERA_FIXED, cam

    def __call__(self, walker, n_done: int, s: float) -> None:
        if self.viewer is None:
            self.open(walker)
        if not self.viewer.is_running():
            raise KeyboardInterrupt
        self.viewer.sync()
        now = time.perf_counter()
        if self.t_wall0 is None:
            self.t_wall0 = now - walker.data.time / self.speed
        lag = walker.data.time / self.speed - (now - self.t_wall0)
        if lag > 0:
            time.sleep(lag)

    def close(self) -> None:
        if self.viewer is not None:
            self.viewer.close()


def watch(gait, steps: int, gains: Gains, hook: ViewerHook):
    """Walk ``gait`` in the registered MuJoCo engine under ``hook``; the RunResult, or None when the window closed."""
    try:
        return engines.get("mujoco").run(
            gait,
            steps,
            gains=gains,
            options=WalkOptions(record_traj=False),
            progress=lambda line: print(line, file=sys.stderr),
            hook=hook,
        )
    except KeyboardInterrupt:
        return None
    finally:
        hook.close()


def run(args: argparse.Namespace) -> int:
    """Execute ``view``."""
    from walker_mj.util.display import require_display

    gait = resolve_robot_gait(args)  # validate the input before anything else
    require_display()  # one line, not GLFW's own warning, when the display cannot be opened
    result = watch(gait, args.steps, gains_from(gait.default_gains, args.kp, args.kd), ViewerHook(args.speed))
    if result is None:
        print("viewer closed", file=sys.stderr)
        return 0
    print(f"status: {result.status}" + (f" ({result.message})" if result.message else ""), file=sys.stderr)
    return exit_code(result.status)
