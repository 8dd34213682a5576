"""walker_mj: HZD gaits for planar bipeds (the seed's three-link walker, RABBIT, any described robot), in the ideal
hybrid model, MuJoCo and Drake.

Pipeline: parameters -> analytic model -> gait -> controller -> simulators ->
comparison -> rendering -> command line.  The entry points::

    walker_mj.load_gait(name_or_path)      # a RobotGait: "default", "seed", "speed-0.80", or a JSON file
    walker_mj.simulate(gait, engine="mujoco", steps=20, settings=None)
    walker_mj.optimize(speed=0.7, name="mine")
    walker_mj.WalkerEnv(gait)              # Gymnasium environment (extra [gym])
    walker_mj.load_robot("rabbit")         # a robot description ("three-link", "rabbit" or a JSON file)
    walker_mj.PlanarModel(robot)           # its analytic model (docs/robots.md)
"""

from walker_mj.render.backend import set_aside_invalid_gl

set_aside_invalid_gl()  # before anything imports mujoco: an unknown MUJOCO_GL must not stop a run that draws nothing

from walker_mj.api import load_gait, optimize, simulate  # noqa: E402
from walker_mj.gait.gains import DEFAULT_GAINS, Gains  # noqa: E402
from walker_mj.exceptions import GaitError, ParamsError, RobotError, SimulationError, WalkerError  # noqa: E402
from walker_mj.model.planar import PlanarModel  # noqa: E402
from walker_mj.params import WalkerParams  # noqa: E402
from walker_mj.robot import RobotDescription, load_robot  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_GAINS",
    "GaitError",
    "Gains",
    "ParamsError",
    "PlanarModel",
    "RobotDescription",
    "RobotError",
    "SimulationError",
    "WalkerEnv",
    "WalkerError",
    "WalkerParams",
    "__version__",
    "load_gait",
    "load_robot",
    "optimize",
    "simulate",
]


def __getattr__(name: str):
    # the environment needs gymnasium (the [gym] extra): imported on first use only
    if name == "WalkerEnv":
        from walker_mj.env import WalkerEnv

        return WalkerEnv
    raise AttributeError(f"module 'walker_mj' has no attribute {name!r}")
