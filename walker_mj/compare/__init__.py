"""The engines against the ideal hybrid model, for every robot: the comparison report and what it measures.

* :mod:`walker_mj.compare.registry_report` -- ``walker-mj compare``: every gait in any registered engines against
  its ideal walk and its designed orbit (targets, statuses, the stance foot, the model cross-check, the settings
  slice); ``report.md``, ``metrics.json``, ``runs.json``, ``periods.png``.
* :mod:`walker_mj.compare.dynamics` -- the analytic model against MuJoCo's, Pinocchio's and Drake's models.
* :mod:`walker_mj.compare.free_dynamics` -- free accelerations, energy and a free swing against MuJoCo's, any robot.
* :mod:`walker_mj.compare.robot_impact` -- the isolated impact in MuJoCo against the model's impact map.
* :mod:`walker_mj.compare.mujoco_poincare` -- MuJoCo's own Poincare map by finite differences.
* :mod:`walker_mj.compare.ground_force` -- the stance foot's ground force, MuJoCo against the analytic model.
* :mod:`walker_mj.compare.report_sections` -- those sections of the report and the settings slice's score.
* :mod:`walker_mj.compare.drake_impact` -- the isolated impact in Drake against the model's impact map.
* :mod:`walker_mj.compare.impact_aware` -- impact-aware outputs against plain ones in MuJoCo.
* :mod:`walker_mj.compare.walk_impacts` -- a walk's impacts against the rigid map.
* :mod:`walker_mj.compare.closed_loop` -- steady states and the joints over the phase of two walks.
* :mod:`walker_mj.compare.compliant_attribution` -- MuJoCo's residual split by the compliant-contact theory.
"""
