"""walker_mj: HZD gaits for the planar three-link biped, ideal hybrid model and MuJoCo.

Pipeline: parameters -> analytic model -> gait -> controller -> simulators ->
comparison -> rendering -> command line.
"""

from walker_mj.exceptions import GaitError, ParamsError, SimulationError, WalkerError
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams

__version__ = "0.1.0"

__all__ = ["GaitError", "ParamsError", "SimulationError", "ThreeLinkModel", "WalkerError", "WalkerParams", "__version__"]
