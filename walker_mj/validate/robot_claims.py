"""A described robot's validation claims (``walker-mj validate --robot NAME``): RABBIT's, read from the runs of
:mod:`walker_mj.validate.robot_measures`, each with its tolerance and why (see :mod:`walker_mj.validate.claims`).

The closed-loop tolerances are the three-link walks' (WALK_WANDER, WALK_WANDER_DQ1): RABBIT's own wander over
starts 1e-12 apart has not been measured; the targets are the loop's ``ok`` rule (period within 1 %, dq1- within 2 %
of the designed orbit) and the motor box.
"""

from __future__ import annotations

from walker_mj.validate.claims import DQ1_WHY, ROUNDOFF_REL, WALK_WANDER, WALK_WANDER_DQ1, WALK_WHY, Claim
from walker_mj.validate.robot_measures import CLF_BOX

ROBOTS_MD = "docs/robots.md, reports/rabbit/report.md"
MATCHED = "RABBIT's generated MJCF at the matched contact (0.2 ms implicitfast, pyramidal, noslip 5), 1 kHz control"
FL = "feedback linearisation, Kp 400, Kd 40"
WANDER_NOTE = "; the three-link walks' wander, not yet measured for RABBIT"
COUNT_WHY = "a count of statuses: exact"

RABBIT: tuple[Claim, ...] = (
    Claim(
        "rabbit_walks_ok",
        "rabbit_walks",
        "status_ok",
        "RABBIT: the ideal engine's and MuJoCo's walks are both the designed walk (status ok)",
        f"shipped gait rabbit_frost; ideal 12 steps, MuJoCo 30 steps, {MATCHED}; {FL}",
        ROBOTS_MD,
        "count",
        0.0,
        COUNT_WHY,
        fmt=".0f",
    ),
    Claim(
        "rabbit_ideal_period",
        "rabbit_walks",
        "ideal_period",
        "RABBIT: the ideal walk's period against the gait file's design period (401- against 41-node zero dynamics)",
        f"shipped gait rabbit_frost, 12 steps, last 10, {FL}",
        ROBOTS_MD,
        "%",
        ROUNDOFF_REL,
        "ROUNDOFF_REL: the two grids' quadrature gap, fixed by the file",
        engine="none",
        relative=True,
        target=("abs<=", 1e-3),
        fmt=".2e",
    ),
    Claim(
        "rabbit_mujoco_period",
        "rabbit_walks",
        "period",
        "RABBIT: MuJoCo's steady period error against the designed orbit",
        f"shipped gait rabbit_frost, 30 steps, last 10, {MATCHED}; {FL}",
        ROBOTS_MD,
        "%",
        WALK_WANDER,
        WALK_WHY + WANDER_NOTE,
        target=("abs<=", 1.0),
    ),
    Claim(
        "rabbit_mujoco_dq1",
        "rabbit_walks",
        "dq1_minus",
        "RABBIT: MuJoCo's steady dq1- error against the designed orbit",
        f"shipped gait rabbit_frost, 30 steps, last 10, {MATCHED}; {FL}",
        ROBOTS_MD,
        "%",
        WALK_WANDER_DQ1,
        DQ1_WHY + WANDER_NOTE,
        target=("abs<=", 2.0),
    ),
    Claim(
        "rabbit_clf_qp_box",
        "rabbit_clf_qp",
        "box_peak",
        f"RABBIT: the CLF-QP's largest applied motor torque in MuJoCo under a {CLF_BOX:g} N m box",
        f"shipped gait rabbit_frost, 12 steps, {MATCHED}; RES-CLF QP (eps 0.05, pd reference at Kp 400, Kd 40)",
        ROBOTS_MD,
        "N m",
        1e-9,
        "the box is a QP constraint: round-off of the exact active-set solution",
        target=("<=", CLF_BOX + 1e-9),
        fmt=".6f",
    ),
    Claim(
        "rabbit_clf_qp_saturated",
        "rabbit_clf_qp",
        "box_saturated",
        "RABBIT: under the binding box the CLF-QP walks every step and says saturated (not ok)",
        f"shipped gait rabbit_frost, 12 steps, {MATCHED}",
        ROBOTS_MD,
        "count",
        0.0,
        COUNT_WHY,
        fmt=".0f",
    ),
    Claim(
        "rabbit_drake_ok",
        "rabbit_drake",
        "status_ok",
        "RABBIT: Drake's walk is the designed walk (status ok)",
        f"shipped gait rabbit_frost, 20 steps, Drake point contact mapped from the MJCF at 0.2 ms; {FL}",
        ROBOTS_MD,
        "count",
        0.0,
        COUNT_WHY,
        engine="drake",
        fast=False,
        fmt=".0f",
    ),
    Claim(
        "rabbit_drake_period",
        "rabbit_drake",
        "period",
        "RABBIT: Drake's steady period error against the designed orbit",
        f"shipped gait rabbit_frost, 20 steps, last 10, Drake mapped; {FL}",
        ROBOTS_MD,
        "%",
        WALK_WANDER,
        WALK_WHY + WANDER_NOTE,
        engine="drake",
        fast=False,
        target=("abs<=", 1.0),
    ),
)

ROBOT_CLAIMS: dict[str, tuple[Claim, ...]] = {"rabbit": RABBIT}
"""Robot name -> its claims (``walker-mj validate --robot NAME``; the three-link walker's are
:data:`walker_mj.validate.claims.CLAIMS`)."""

ROBOT_BY_NAME = {c.name: c for claims in ROBOT_CLAIMS.values() for c in claims}
