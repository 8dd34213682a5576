"""MuJoCo's soft-contact touchdown against the rigid impact map of the analytic model (the seed's walker on the
generic stack: its generated MJCF and PlanarModel)."""

import math

from walker_mj.compare.robot_impact import isolated_impact
from walker_mj.gait.gaitfile import default_gait
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.sim.mujoco_settings import preset

GAIT = as_robot_gait(default_gait())
MJCF = preset("matched")
STIFF_OVERDAMPED = MJCF.replace(timestep=1e-4, solref=(0.001, 4.0))


def test_contact_law_alone_converges_to_rigid_impact_map():
    """A stiff overdamped contact (1 ms, damping ratio 4, 0.1 ms step), no gravity, gives dq+ within 1.5 %, F2 within 2 %.

    Measured 0.9 % and 0.2 % (shipped solimp 0.9 / 0.999 / 0.2 mm): with the weight and the old stance foot
    removed the only differences left are the finite 2 ms duration (configuration moves ~2 mrad) and a
    1.7 % rebound, so the margin is ~2x.
    """
    r = isolated_impact(GAIT, STIFF_OVERDAMPED, contact_only=True)
    assert r["dq_plus_error"] <= 0.015
    assert r["impulse_error"] <= 0.02


def test_critically_damped_contact_rebounds_with_exp_minus_two():
    """With damping ratio 1 the spring-damper releases the foot at e^-2 = 13.5 % of its approach speed (+-2 %)."""
    # a linear spring-damper needs a (nearly) constant impedance: solimp 0.99 -> 0.999
    linear = MJCF.replace(timestep=1e-4, solref=(0.002, 1.0), solimp=(0.99, 0.999, 0.001, 0.5, 2.0))
    r = isolated_impact(GAIT, linear, contact_only=True)
    assert abs(r["restitution"] - math.exp(-2.0)) <= 0.02
    assert r["bounce_height"] > 0.0


def test_default_impact_is_short_shallow_and_meets_the_targets():
    """The shipped contact's transient lasts under 10 ms and penetrates under 2 mm; dq+ is within 5 % of the rigid
    map and the impulse within 10 % (targets), within 2 % of the map followed by passive motion over the transient.

    Measured 1.7 % and 1.8 % (1.2-2.1 % over the phase of the first contact within a timestep; shipped
    solimp 0.9 / 0.999 / 0.2 mm): what is left is gravity acting on the passive robot during the 0.8 ms
    transient; against the ideal map followed by 0.8 ms of passive motion it is 0.5 %.
    """
    r = isolated_impact(GAIT, MJCF)
    assert 0.0 < r["duration"] <= 0.01
    assert r["peak_penetration"] <= 2e-3
    assert r["dq_plus_error"] <= 0.05
    assert r["impulse_error"] <= 0.10
    assert r["dq_plus_error_passive_ref"] <= 0.02


def test_impact_error_shrinks_with_transient_duration():
    """A 4x slower contact (2 ms, ratio 6) lasts longer and misses dq+ by more than the default 0.5 ms contact."""
    fast = isolated_impact(GAIT, MJCF)
    slow = isolated_impact(GAIT, MJCF.replace(solref=(0.002, 6.0)))
    assert slow["duration"] > 2.0 * fast["duration"]
    assert slow["dq_plus_error"] > 1.5 * fast["dq_plus_error"]


def test_impact_depth_against_the_solimp_width_sets_its_stiffness():
    """The shipped impact goes deeper than the solimp width (it reaches dmax); a 1 mm width, deeper than the impact,
    keeps it on dmin's soft end: it ends at least 1.5x later and 0.5 points further from the rigid map's dq+.

    Measured (default gait, 0.2 ms): width 0.2 mm (shipped) 0.22 mm deep, 0.8 ms, dq+ 1.66 %; width 1 mm
    0.49 mm deep, 2.2 ms, dq+ 3.06 %.
    """
    shipped = isolated_impact(GAIT, MJCF)
    assert shipped["peak_penetration"] >= MJCF.solimp[2]
    wide = isolated_impact(GAIT, MJCF.replace(solimp=MJCF.solimp[:2] + (1e-3,) + MJCF.solimp[3:]))
    assert wide["peak_penetration"] < 1e-3
    assert wide["duration"] > 1.5 * shipped["duration"]
    assert wide["dq_plus_error"] > shipped["dq_plus_error"] + 0.005


def test_the_ensemble_starts_shift_the_first_contact_within_a_timestep():
    """Starting a fraction of a timestep earlier (validate's ensemble) moves the first contact, not the physics: the
    dq+ error stays within the targets and the impact's duration within one timestep of the start at the touchdown."""
    base = isolated_impact(GAIT, MJCF)
    for k in (4, 8, 12):
        r = isolated_impact(GAIT, MJCF, lead=k * MJCF.timestep / 16)
        assert r["dq_plus_error"] <= 0.05
        assert abs(r["duration"] - base["duration"]) <= MJCF.timestep + 1e-12
