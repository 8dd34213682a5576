"""MuJoCo against the ideal hybrid model: dynamics, impact, closed loop, contact study, report.

* :mod:`walker_mj.compare.dynamics` -- mass matrix, free accelerations, energy (no contact).
* :mod:`walker_mj.compare.impact` -- the touchdown transient against the rigid impact map;
  :class:`~walker_mj.sim.mujoco_settings.MujocoSettings` (timestep, integrator, solref, ...).
* :mod:`walker_mj.compare.closed_loop` -- both engines walking the same gait, step by step.
* :mod:`walker_mj.compare.contact_study` -- the sweep over MuJoCo's contact options.
* :mod:`walker_mj.compare.report` -- ``report.md``, figures and ``metrics.json``.
"""
