"""The settings map (walker-mj study) on a tiny grid: its errors behave as the contact mechanics say,
its slopes are finite, MuJoCo's time-constant clamp is reported, and its outputs are safe."""

import math

import mujoco
import numpy as np
import pytest

import walker_mj
from walker_mj.cli.main import main
from walker_mj.study import backend
from walker_mj.study.map_report import write_report
from walker_mj.study.settings_map import fit_slope, run_map
from walker_mj.util.atomic import OutputExistsError


@pytest.fixture(scope="module")
def quick_map():
    """The quick map of the default gait: 10-step walks, steady state over the last 4."""
    return run_map(["default"], quick=True, n_steps=10, tail=4, jobs=2, progress=False)


def _effective(point):
    """What MuJoCo runs at ``point`` in the seed's walker's generated MJCF (the map's walker)."""
    return backend.effective_of(backend.robot_walker(point, walker_mj.load_robot("three-link")))


def _axis(mp, name):
    return sorted((r for r in mp["results"] if r["axis"] == name), key=lambda r: r["value"])


def test_every_point_walked_or_says_why(quick_map):
    """Each point records its effective settings and a walk status; the matched point walks regularly."""
    for r in quick_map["results"]:
        assert "effective" in r and "walk" in r and "impact" in r, r
        assert r["walk"].get("status") or r["walk"].get("error")
    m = next(r for r in quick_map["results"] if r["axis"] == "preset" and r["value"] == "matched")
    assert m["walk"]["regular"] and abs(m["walk"]["period_rel_error"]) < 0.01


def test_error_shrinks_as_contact_stiffens(quick_map):
    """The matched (stiffest) contact has the smallest period error; impact dq+ error and duration grow with tc."""
    rows = _axis(quick_map, "timeconst_dr6")
    per = [abs(r["walk"]["period_rel_error"]) for r in rows]
    dqp = [r["impact"]["dq_plus_error"] for r in rows]
    dur = [r["impact"]["duration"] for r in rows]
    assert all(r["walk"]["regular"] for r in rows)
    assert per[0] < min(per[1:]) and dqp[0] < dqp[1] < dqp[2], (per, dqp)  # sink and impact compete in between
    assert dur[0] < dur[1] < dur[2]  # a softer contact makes a longer impact


def test_error_shrinks_with_foot_radius(quick_map):
    """The rolling foot shortens the period: the signed period error falls with the radius (0.1 -> 3 -> 10 mm)
    and is largest at 10 mm (near the point foot it crosses MuJoCo's positive impact residual)."""
    per = [r["walk"]["period_rel_error"] for r in _axis(quick_map, "foot_radius")]
    assert per[0] > per[1] > per[2], per
    assert abs(per[2]) > max(abs(per[0]), abs(per[1])), per


def test_slopes_finite_and_physical(quick_map):
    """The fitted orders are finite; the period error is linear in the foot radius (slope within 0.7..1.5)."""
    f = quick_map["fits"]["foot_radius"]["default"]["period_rel_error"]
    assert math.isfinite(f["slope"]) and 0.7 < f["slope"] < 1.5, f
    g = quick_map["fits"]["timeconst_dr6"]["default"]["dq_plus_error"]
    assert math.isfinite(g["slope"]) and 0.3 < g["slope"] < 1.5, g


def test_fit_slope_recovers_a_power_law():
    """fit_slope finds p of e0 + c x^p (floor removed) and flags a non-monotone series."""
    x = np.array([1e-4, 1e-3, 3e-3, 1e-2, 3e-2])
    f = fit_slope(x, -0.002 + 50.0 * x**1.5)
    assert abs(f["slope"] - 1.5) < 0.01 and f["power_law"]  # the floor holds c x0^p too: a small bias
    assert not fit_slope(x, [0.0, 0.01, -0.01, 0.02, -0.03])["power_law"]


def test_clamp_reported_where_tc_below_two_timesteps(quick_map):
    """At 1 ms the matched 0.5 ms contact runs at MuJoCo's clamp, 2 ms; the map lists it; 0.2 ms is not clamped."""
    rows = {r["value"]: r["effective"] for r in _axis(quick_map, "timestep")}
    assert rows[1e-3]["clamped"] and rows[1e-3]["timeconst_effective"] == pytest.approx(2e-3)
    assert rows[1e-3]["timeconst_requested"] == pytest.approx(5e-4)
    assert not rows[2e-4]["clamped"]
    assert any(c["timestep"] == pytest.approx(1e-3) for c in quick_map["clamped"])
    eff = _effective({"solref": [2e-4, 6.0]})
    assert eff["clamped"] and eff["timeconst_effective"] == pytest.approx(4e-4)


def test_control_period_is_whole_physics_steps():
    """At a 2 ms timestep the 1 ms control period cannot hold: it becomes one physics step, and says so."""
    eff = _effective({"timestep": 2e-3})
    assert eff["substeps"] == 1 and eff["control_dt"] == pytest.approx(2e-3) and eff["control_dt_rounded"]


def test_mujoco_default_preset_is_mujocos_own():
    """The mujoco-default preset carries MuJoCo's compiled defaults (an empty model with one sphere)."""
    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom type='sphere' size='0.1'/></worldbody></mujoco>")
    md = backend.settings({"preset": "mujoco-default"})
    assert md.timestep == m.opt.timestep and md.impratio == m.opt.impratio
    assert md.solref == pytest.approx(m.geom_solref[0]) and md.solimp == pytest.approx(m.geom_solimp[0])
    assert md.friction == m.geom_friction[0, 0] and md.noslip_iterations == m.opt.noslip_iterations
    assert _effective({"preset": "mujoco-default"})["timeconst_effective"] == pytest.approx(m.geom_solref[0][0])


def test_angular_momentum_about_contact(quick_map):
    """Ideal impact: L+/L- = 1 about the contact point; MuJoCo's loss grows with tc and is mostly gravity's moment."""
    rows = _axis(quick_map, "timeconst_dr6")
    for r in rows:
        assert abs(r["impact"]["ratio_ideal"] - 1.0) < 1e-9
    dev = [1.0 - r["impact"]["ratio_mujoco"] for r in rows]
    assert dev[0] < dev[1] < dev[2]
    soft = rows[-1]["impact"]
    dev_g = 1.0 - soft["ratio_gravity"]
    assert abs(dev[-1] - dev_g) < 0.3 * dev[-1], (dev[-1], dev_g)


@pytest.mark.slow  # the default suite stays under 5 minutes; run with -m slow
def test_report_refuses_overwrite_and_replots(quick_map, tmp_path, capsys):
    """The report, JSON and figures are written; a second write or `study` run refuses without --force."""
    out = tmp_path / "map"
    md = write_report(quick_map, out)
    text = md.read_text()
    assert "What to expect at MuJoCo's defaults" in text and "clamped" in text
    assert (out / "settings_map.json").is_file() and len(list((out / "figures").glob("*.png"))) >= 5
    with pytest.raises(OutputExistsError):
        write_report(quick_map, out)
    before = md.read_bytes()
    rc = main(["study", "--quick", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "exists" in err and "Traceback" not in err and md.read_bytes() == before
    rc = main(["study", "--out", str(out), "--replot"])  # rebuilding the report overwrites it: --force too
    assert rc == 2 and md.read_bytes() == before and "exists" in capsys.readouterr().err


def test_replot_applies_the_analysis_to_a_saved_map(quick_map):
    """A map read back from its JSON gives the same fits and table (the replot path, without figures)."""
    import json

    from walker_mj.study.settings_map import summarize

    back = summarize(json.loads(json.dumps(quick_map)))
    assert back["expectations"] == quick_map["expectations"]
    f0 = quick_map["fits"]["foot_radius"]["default"]["period_rel_error"]["slope"]
    assert back["fits"]["foot_radius"]["default"]["period_rel_error"]["slope"] == pytest.approx(f0)


def test_bad_gait_name_is_one_error_line(tmp_path, capsys):
    """An unknown map gait: one error line, exit 2, nothing written."""
    rc = main(["study", "--gaits", "speed_9.99.json", "--out", str(tmp_path / "m")])
    err = capsys.readouterr().err
    assert rc == 2 and "speed_9.99.json" in err and not (tmp_path / "m").exists()


@pytest.mark.parametrize("point", [{}, {"solref": [5e-4, 1.0]}])
def test_angular_momentum_agrees_with_the_closed_form_oracle(point):
    """The map's L- (MuJoCo's subtree momenta of the generated MJCF about the floor point below the impacting 1 mm
    foot sphere) equals the closed-form oracle's angular momentum of the pre-impact state about the swing foot,
    ``ThreeLinkModel.angular_momentum``, to 1e-4 (the sphere's centre is 1 mm off the foot point); the rigid
    map's ratio is 1 to 1e-9 and MuJoCo's loss is within 20 % of what gravity's moment explains."""
    from walker_mj.gait.gaitfile import default_gait
    from oracle.three_link import ThreeLinkModel
    from walker_mj.study.measure import map_gait
    from walker_mj.compare.robot_impact import isolated_impact

    g = map_gait("default")
    im = isolated_impact(g, backend.settings(point))
    oracle = ThreeLinkModel(default_gait().params)
    L = oracle.angular_momentum(g.q_minus, g.dq_minus, about=oracle.swing_foot(g.q_minus))
    assert abs(im["L_minus"] / L - 1.0) < 1e-4, (im["L_minus"], L)
    assert abs(im["ratio_ideal"] - 1.0) < 1e-9
    assert abs((1.0 - im["ratio_mujoco"]) - (1.0 - im["ratio_gravity"])) < 0.2 * (1.0 - im["ratio_mujoco"])


def test_report_says_which_points_were_resumed():
    """A map finished with --resume says how many points came from the earlier run's journal (its wall time is not
    this run's); a map without resumed points says nothing of it."""
    from walker_mj.study.map_report import _resumed_text

    mp = {"n_points": 2120, "n_measured": 2100, "n_resumed": 454}
    text = _resumed_text(mp)
    assert "454 of the 2100" in text and "other 1646" in text
    assert _resumed_text({**mp, "n_resumed": 0}) == "" and _resumed_text({"n_points": 5}) == ""


def test_report_cells_name_every_walk_that_is_not_the_designed_one():
    """The committed map's expectations table marks every cell whose walk is not `ok` with its reason (a slipping
    or bouncing walk is named, not left bare as if it were the designed walk), and leaves `ok` cells bare."""
    import json
    from pathlib import Path

    from walker_mj.study.map_report import MARKED, expectations_table
    from walker_mj.study.settings_map import summarize

    mp = summarize(json.loads((Path(__file__).parents[1] / "reports/settings_map/settings_map.json").read_text()))
    lines = expectations_table(mp)[2:]
    statuses = []
    for row, line in zip(mp["expectations"], lines, strict=True):
        for x, cell in zip(mp["gaits"], line.split("|")[2:-1], strict=True):
            st = row["gaits"][x]["status"]
            statuses.append(st)
            if st == "ok":
                assert "**" not in cell and "†" not in cell, (row["setting"], x, cell)
            elif st in MARKED:
                assert f"**{st}**" in cell, (row["setting"], x, cell)
            else:
                assert "†" in cell or "irregular" in cell or st in cell, (row["setting"], x, cell)
    assert "slipping" in statuses and "ok" in statuses  # the table exercises both kinds of cell
