"""An example walker_mj plugin: one engine, one controller and one sweep kind (see pyproject.toml).

* engine ``mujoco_python``: the three-link MJCF walker in MuJoCo, every control period stepped by the
  walking loop's Python ticks (no compiled ticks): a contact engine built from the shipped
  :class:`~walker_mj.sim.mujoco_plant.MujocoPlant` with its accelerator turned off;
* controller ``critical``: the gait's feedback-linearising HZD law with critically damped outputs,
  kd = 2 sqrt(kp) at the given kp;
* sweep kind ``leg_mass``: the plant's hip-side leg link's mass (``leg[0].mass``, the description's field: the
  three-link walker's leg, RABBIT's femur) scaled by 0.8 .. 1.2 while the controller keeps the nominal model;
* robot ``rabbit_light``: RABBIT with a 10 kg torso (12 kg shipped), a description built in Python.
"""

from __future__ import annotations

import dataclasses
import math

from walker_mj.control import controller_for
from walker_mj import engines
from walker_mj.gait.gains import Gains
from walker_mj.exceptions import WalkerError
from walker_mj.robot import load_robot
from walker_mj.robust.sweeps import SweepKind
from walker_mj.sim.mujoco_plant import MujocoPlant
from walker_mj.sim.mujoco_robot import RobotWalker


class PythonTicksPlant(MujocoPlant):
    """MuJoCo behind the loop's seam, every tick run by the loop itself."""

    engine, label = "mujoco_python", "MuJoCo (Python ticks)"

    def accelerator(self, walk):
        return None


def _plant(gait, settings):
    if settings is not None:
        raise WalkerError("the mujoco_python engine walks the robot's MJCF at its own settings")
    return PythonTicksPlant(RobotWalker(gait.plant))  # any robot: its description's generated MJCF


ENGINE = engines.Engine(
    "mujoco_python",
    engines.contact_engine(_plant),
    doc="MuJoCo (the robot's generated MJCF), every control period in the loop's Python ticks",
)


def critical(gait, gains, torque_limit, **options):
    """The gait's HZD law (feedback linearisation) with kd = 2 sqrt(kp): critically damped outputs."""
    return controller_for(
        gait, Gains(gains.kp, 2.0 * math.sqrt(gains.kp)), torque_limit=torque_limit, kind="fl", **options
    )


LEG = "leg[0].mass"
"""The description field scaled (:func:`walker_mj.robust.perturb.plant_fields`)."""


def _cases(spec):
    n = spec.n or 5
    scales = [0.8 + 0.4 * i / (n - 1) for i in range(n)] if n > 1 else [1.0]
    return [{"n_steps": spec.steps or 10, "plant": {LEG: round(s, 12)}} for s in scales]


def _summary(runs, ok):
    walked = [r["inputs"]["plant"][LEG] for r in runs if ok(r)]
    return {"n_ok": len(walked), "n_runs": len(runs), "leg_mass_scales_walked": walked}


def _lines(summary):
    scales = ", ".join(f"{s:.2f}" for s in summary["leg_mass_scales_walked"]) or "none"
    return [f"leg mass scales walked: {scales} ({summary['n_ok']} of {summary['n_runs']})"]


def _plot(plt, runs):
    fig, ax = plt.subplots(figsize=(5.6, 3.4), layout="constrained")
    ax.plot([r["inputs"]["plant"][LEG] for r in runs], [r["steps"] for r in runs], "o-")
    ax.set_xlabel("leg mass / nominal")
    ax.set_ylabel("steps walked")
    return fig


LEG_MASS = SweepKind("leg_mass", _cases, _summary, _lines, _plot, "MuJoCo: the plant's leg mass scaled")


def rabbit_light():
    """RABBIT with a 10 kg torso: the shipped description with one value (and its source) changed."""
    rabbit = load_robot("rabbit")
    sources = {**rabbit.sources, "torso.mass": "walker_mj_example_plugin: RABBIT's torso lightened to 10 kg"}
    torso = dataclasses.replace(rabbit.torso, mass=10.0)
    return dataclasses.replace(rabbit, name="rabbit_light", torso=torso, sources=sources)
