"""The validation suite: claims, comparison with the committed outputs, the command, and the committed matrix."""

from __future__ import annotations

import json
import math
from decimal import Decimal
import subprocess
import sys
from pathlib import Path

import pytest

from walker_mj.exceptions import WalkerError
from walker_mj.validate import suite
from walker_mj.validate.claims import BY_NAME, CLAIMS
from walker_mj.validate.measures import MEASURES
from walker_mj.validate.references import DOCS_VERSIONS, References, committed, file_name

ROOT = Path(__file__).resolve().parents[1]


def _cli(*args, timeout=120):
    return subprocess.run(
        [sys.executable, "-m", "walker_mj.cli.main", "validate", *args], capture_output=True, text=True, timeout=timeout
    )


def _output(mj, drake, values):
    st = {"mujoco": mj, "drake": drake}
    return (file_name(st), {"provenance": st, "claims": [{"name": k, "measured": v} for k, v in values.items()]})


def test_every_claim_is_complete():
    """Each claim names a known measure, a tolerance with its reason, a source, and an engine; names are unique."""
    assert len(BY_NAME) == len(CLAIMS)
    for c in CLAIMS:
        assert c.measure in MEASURES, c.name
        assert c.why.strip() and c.source.strip() and c.settings.strip(), c.name
        assert c.engine in ("mujoco", "drake", "none"), c.name
        assert c.tol > 0 or c.unit == "count", f"{c.name}: only a count may need an exact match"


def test_select():
    """The default is the fast subset, --full is every claim, names pick claims or whole measures, unknown names fail."""
    fast, full = suite.select(), suite.select(full=True)
    assert set(c.name for c in fast) < set(c.name for c in full) == set(BY_NAME)
    assert [c.name for c in suite.select(["design_default"])] == ["design_period", "design_delta2"]
    with pytest.raises(WalkerError, match="unknown claim 'nope'"):
        suite.select(["walk_period", "nope"])


def test_row_passes_only_within_tolerance_and_target():
    """A figure within tolerance of its committed value passes; outside it, beyond the docs' target, or not
    finite, it fails; without a committed value it is 'new'."""
    installed = {"mujoco": "9.9", "drake": None}
    refs = References(installed, outputs=[_output("9.9", None, {"walk_period": -0.29, "impact_dq_plus": 4.98})])
    c = BY_NAME["walk_period"]
    assert suite._row(c, -0.29 + 0.99 * c.tol, None, refs)["result"] == "pass"
    assert suite._row(c, -0.29 - 1.01 * c.tol, None, refs)["result"] == "fail"
    assert suite._row(c, math.nan, None, refs)["result"] == "fail"
    dq = BY_NAME["impact_dq_plus"]  # target: <= 5 %
    assert suite._row(dq, 5.01, None, refs)["result"] == "fail"
    assert suite._row(BY_NAME["walk_dq1_minus"], 0.01, None, refs)["result"] == "new"
    assert suite._row(c, None, "skipped: no Drake", refs)["result"] == "skip"
    assert suite._row(c, None, "the run failed: RuntimeError: x", refs)["result"] == "fail"


def test_reference_is_the_installed_versions_output():
    """A MuJoCo claim compares with the output of the installed MuJoCo; without one, with the docs' output,
    marked as another version; Drake claims need both versions to match."""
    docs = _output(DOCS_VERSIONS["mujoco"], DOCS_VERSIONS["drake"], {"walk_period": -0.29, "drake_impact_mapped": 4.2})
    new = _output("9.9", "1.0", {"walk_period": -0.20, "drake_impact_mapped": 4.3})
    refs = References({"mujoco": "9.9", "drake": "1.0"}, outputs=[docs, new])
    assert refs.lookup("walk_period", "mujoco") == (-0.20, new[0], True)
    other = References({"mujoco": "9.8", "drake": "1.0"}, outputs=[docs, new])
    assert other.lookup("walk_period", "mujoco") == (-0.29, docs[0], False)
    assert other.lookup("drake_impact_mapped", "drake") == (4.2, docs[0], False)


def test_cli_bad_input_is_one_line(tmp_path):
    """Unknown claims, an unreadable --reference and an existing --out without --force: one line, exit 2,
    the existing file untouched."""
    r = _cli("--claims", "nope", "--out", str(tmp_path / "v.json"))
    assert r.returncode == 2 and r.stderr.strip().count("\n") == 0 and "unknown claim 'nope'" in r.stderr
    r = _cli("--claims", "design_default", "--reference", str(tmp_path / "missing.json"))
    assert r.returncode == 2 and "does not exist" in r.stderr and "Traceback" not in r.stderr
    (tmp_path / "v.json").write_text("keep")
    r = _cli("--claims", "design_default", "--out", str(tmp_path / "v.json"))
    assert r.returncode == 2 and "exists" in r.stderr
    assert (tmp_path / "v.json").read_text() == "keep"


def test_cli_runs_claims_against_the_committed_output(tmp_path):
    """'walker-mj validate --claims design_default' recomputes the closed-form orbit, prints measured against
    committed with the tolerance, passes, and writes a stamped JSON."""
    out = tmp_path / "v.json"
    r = _cli("--claims", "design_default", "--quiet", "--out", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "design_period" in r.stdout and "+-1e-06" in r.stdout and "2 passed, 0 failed" in r.stdout
    doc = json.loads(out.read_text())
    assert doc["provenance"]["mujoco"] and [row["result"] for row in doc["claims"]] == ["pass", "pass"]


def test_committed_outputs_cover_every_claim():
    """The docs' committed output (a --full run) holds a measured value for every claim, and every committed
    output names its versions in its file name."""
    outs = dict(committed())
    docs = outs[file_name(DOCS_VERSIONS)]
    measured = {r["name"] for r in docs["claims"] if r["measured"] is not None}
    assert measured == set(BY_NAME)
    for name, doc in outs.items():
        assert name == file_name(doc["provenance"])


STATED = {
    "mass_matrix": ("docs/validation.md", "**{}** (5e-16", "5.6e-11"),
    "mass_matrix_rot": ("docs/validation.md", "({} with the 1e-9", "5e-16"),
    "free_acceleration": ("docs/validation.md", "**{}** (2.1e-9", "9.3e-10"),
    "energy_pinned": ("docs/validation.md", "m_tot g z_st` to {} with", "2.1e-11"),
    "rk4_energy_drift": ("docs/validation.md", "conserves it to {} and", "4e-15"),
    "rk4_state": ("docs/validation.md", "the analytic ODE to {} m/rad", "1.8e-11"),
    "implicitfast_energy_drift": ("docs/validation.md", "drifts by {} (first order", "2.7e-4"),
    "impact_dq_plus": ("docs/validation.md", "| 5 % | **{} %**", "1.66"),
    "impact_dq_plus_passive": ("docs/validation.md", "({} % against the ideal map", "0.53"),
    "impact_impulse": ("docs/validation.md", "| 10 % | **{} %**", "1.82"),
    "impact_duration": ("docs/results.md", "over the {} ms impact", "0.8"),
    "impact_penetration": ("docs/drake.md", "MuJoCo 1.66 % (0.8 ms, {} mm)", "0.22"),
    "impact_dq_plus_mujoco_default": ("docs/validation.md", "| {} % |\n| impact: impulse", "28.5"),
    "impact_impulse_mujoco_default": ("docs/validation.md", "| {} % |\n| steady state: period", "33.7"),
    "walk_period": ("docs/validation.md", "| 1 % | **{} %**", "-0.19"),
    "walk_step_length": ("docs/validation.md", "| 1 % | **{} %**", "-0.00"),
    "walk_dq1_minus": ("docs/validation.md", "| 2 % | **{} %**", "+0.07"),
    "walk_q_rms": ("docs/validation.md", "**{} rad**", "7.4e-5"),
    "walk_eig_mujoco": ("docs/validation.md", "**0.708 / {}**", "0.710"),
    "walk_eig_ideal": ("docs/results.md", "dominant eigenvalue, {},", "0.70787"),
    "walk_grf": ("docs/validation.md", "| (5 %, ours) | **{} %**", "0.07"),
    "walk_peak_torque": ("docs/results.md", "**38.8 / {} N m**", "39.9"),
    "torque_impact_aware": ("docs/validation.md", "**{} / 51.4 N m**", "42.4"),
    "torque_plain": ("docs/validation.md", "**42.4 / {} N m**", "51.4"),
    "torque_impact_aware_mujoco_default": ("docs/validation.md", "| {} / 145.8 N m |", "55.2"),
    "torque_plain_mujoco_default": ("docs/validation.md", "| 55.2 / {} N m |", "145.8"),
    "design_period": ("docs/results.md", "period {} s; peak motor torque", "0.848"),
    "design_delta2": ("docs/results.md", "delta^2 = {};", "0.708"),
    "arc_period_1mm": ("docs/arc_feet.md", "| 1 mm  | 0.8491 / 0.8487 s | {} % |", "+0.04"),
    "arc_period_20mm": ("docs/arc_feet.md", "| 20 mm | 0.8616 / 0.8606 s | {} % |", "+0.12"),
    "arc_period_50mm": ("docs/arc_feet.md", "| 50 mm | 0.8770 / 0.8768 s | {} % |", "+0.03"),
    "arc_dq1_1mm": ("docs/arc_feet.md", "| 1 mm  | 0.8491 / 0.8487 s | +0.04 % | {} % |", "+0.09"),
    "arc_dq1_20mm": ("docs/arc_feet.md", "| 20 mm | 0.8616 / 0.8606 s | +0.12 % | {} % |", "+0.12"),
    "arc_dq1_50mm": ("docs/arc_feet.md", "| 50 mm | 0.8770 / 0.8768 s | +0.03 % | {} % |", "+0.08"),
    "arc_20mm_vs_point": ("docs/results.md", "20 mm sphere, against the point-foot ideal | {} % |", "-6.29"),
    "arc_20mm_vs_arc": ("docs/results.md", "against the arc-foot ideal of 20 mm | {} % |", "-0.00"),
    "library_period_speed-0.50": ("docs/results.md", "| ok -0.82 % | ok {} % |", "-0.02"),
    "library_period_speed-0.60": ("docs/results.md", "| ok -0.60 % | ok {} % |", "-0.22"),
    "library_period_speed-0.70": ("docs/results.md", "| ok -0.42 % | ok {} % |", "-0.29"),
    "library_period_speed-0.80": ("docs/results.md", "| ok -0.37 % | ok {} % | ok -0.33 %", "-0.30"),
    "library_period_speed-0.90": ("docs/results.md", "| ok -0.30 % | ok {} % | ok -0.29 %", "-0.30"),
    "library_period_speed-1.00": ("docs/results.md", "| ok -0.30 % | ok {} % |", "-0.26"),
    "drake_mass_matrix": ("docs/results.md", "(J^T M J against De) to {}", "5.6e-11"),
    "drake_impact_mapped": ("docs/results.md", "error falls from {} % at 0.2 ms", "4.25"),
    "drake_impact_mapped_fine": ("docs/results.md", "at 0.2 ms to {} % at 0.02 ms", "2.65"),
    "drake_impact_mapped_fine_passive": ("docs/results.md", "they fall to 0.53 % and {} %", "0.12"),
    "drake_impact_defaults": ("docs/drake.md", "Drake defaults {} %.", "13.8"),
    "drake_mapped_default": ("docs/results.md", "| -0.31 % (ok) | {} % (ok) |", "-0.39"),
    "drake_mapped_speed-1.00": ("docs/results.md", "| -0.29 % (ok) | {} % (ok) |", "-0.34"),
    "drake_defaults_speed-1.00": ("docs/results.md", "| -0.34 % (ok) | {} % (other_orbit) |", "-0.76"),
}
"""Where the docs print each claim's figure: claim -> (file, the text around it with ``{}`` for the figure, the
figure as printed); :func:`test_docs_figures_agree_with_the_committed_output` checks that the text is there and that
the printed figure is within the claim's tolerance (plus its rounding) of the docs' committed suite output."""


def _docs_values() -> dict:
    docs = dict(committed())[file_name(DOCS_VERSIONS)]
    return {r["name"]: r["measured"] for r in docs["claims"]}


def test_docs_figures_agree_with_the_committed_output():
    """Every figure the README and docs print for a claim is there, and within the claim's tolerance (plus the
    printed rounding) of the committed suite output at the versions the docs name."""
    values = _docs_values()
    for name, (path, text, printed) in STATED.items():
        assert text.format(printed) in (ROOT / path).read_text(), f"{name}: '{text.format(printed)}' not in {path}"
        rounding = 0.5 * 10.0 ** Decimal(printed).as_tuple().exponent
        committed_value = values[name]
        gap = abs(float(printed) - committed_value)
        assert gap <= BY_NAME[name].tolerance(committed_value) + rounding, (name, printed, committed_value)


def test_a_contact_change_fails_the_impact_claims():
    """The impact tolerance is tight enough for a real engine change: the former 1 mm solimp width (dq+ about
    3.1 %) fails impact_dq_plus against the committed 0.2 mm figure."""
    from walker_mj.compare.robot_impact import isolated_impact
    from walker_mj.gait.gaitfile import default_gait
    from walker_mj.gait.robot_gait import as_robot_gait
    from walker_mj.provenance import stamp
    from walker_mj.sim.mujoco_settings import preset

    from walker_mj.validate.measures import IMPACT_ENSEMBLE, ensemble_figures

    st, g = preset("matched"), as_robot_gait(default_gait())
    wide = st.replace(solimp=(st.solimp[0], st.solimp[1], 0.001, st.solimp[3], st.solimp[4]))
    leads = [k * wide.timestep / IMPACT_ENSEMBLE for k in range(IMPACT_ENSEMBLE)]
    f = ensemble_figures({"dq": [100.0 * isolated_impact(g, wide, lead=t)["dq_plus_error"] for t in leads]})
    refs = References(stamp(), outputs=list(committed()))
    spread = (f["dq_min"], f["dq_max"], IMPACT_ENSEMBLE)
    assert suite._row(BY_NAME["impact_dq_plus"], f["dq"], None, refs, spread)["result"] == "fail", f


def test_impact_claims_are_medians_of_an_ensemble_that_a_round_off_start_does_not_move():
    """Issue 29, item 6a: one isolated impact's dq+ error jumps by more than its old 0.05-point tolerance when the
    stance angle moves by 1e-12 rad (1.659 -> 1.751 %); the claim is now the median of 16 starts over the phase of
    the first contact, printed with its range, and that median from the moved start stays within the tolerance the
    range gives."""
    import numpy as np

    from walker_mj.compare.robot_impact import transient
    from walker_mj.gait.gaitfile import default_gait
    from walker_mj.gait.robot_gait import as_robot_gait
    from walker_mj.sim.mujoco_settings import preset
    from walker_mj.validate.claims import IMPACT_TOL
    from walker_mj.validate.measures import IMPACT_ENSEMBLE, ensemble_figures

    g, st = as_robot_gait(default_gait()), preset("matched")
    model = g.model()

    def error(q, lead=0.0):  # the dq+ error of one impact from (q, the gait's dq-) [%]
        dq_plus = model.impact(q, g.dq_minus)[1]
        return (
            100.0
            * np.linalg.norm(transient(g, st, q, g.dq_minus, lead=lead).end["dq"] - dq_plus)
            / np.linalg.norm(dq_plus)
        )

    claim, figures = BY_NAME["impact_dq_plus"], MEASURES["impact_matched"]()
    assert claim.ensemble and figures["ensemble"] == IMPACT_ENSEMBLE
    assert figures["dq_plus_min"] < figures["dq_plus"] < figures["dq_plus_max"]
    moved = [np.array(g.q_minus, float) + [k * 1e-12, 0.0, 0.0] for k in range(1, 6)]
    base = error(np.array(g.q_minus, float))
    assert max(abs(error(q) - base) for q in moved) > IMPACT_TOL  # the case: a sample, not a fact
    tol = claim.tolerance(figures["dq_plus"], figures["dq_plus_max"] - figures["dq_plus_min"])
    leads = [k * st.timestep / IMPACT_ENSEMBLE for k in range(IMPACT_ENSEMBLE)]
    for q in moved[:2]:
        dq = [error(q, t) for t in leads]
        assert abs(ensemble_figures({"dq": dq})["dq"] - figures["dq_plus"]) <= tol
    refs = References({"mujoco": "none", "drake": None}, outputs=[_output("none", None, {"impact_dq_plus": 1.7})])
    spread = (figures["dq_plus_min"], figures["dq_plus_max"], IMPACT_ENSEMBLE)
    row = suite._row(claim, figures["dq_plus"], None, refs, spread)
    assert row["ensemble"]["starts"] == 16 and row["tolerance"] == pytest.approx(tol)
    text = suite.table({"claims": [row], "provenance": {}, "summary": {"pass": 1, "fail": 0, "new": 0, "skip": 0},
                        "wall_time": 0.0})  # fmt: skip
    assert "(median of 16: " in text, text


@pytest.mark.slow  # the default suite stays under 5 minutes; run with -m slow
def test_a_contact_change_fails_the_walk_claims():
    """The closed-loop tolerance sees a contact change of a few tenths of a point: the default gait with the former
    1 mm solimp width (docs/validation.md: +0.06 % against -0.29 % at 0.2 mm) fails walk_period against the
    installed version's committed value."""
    from walker_mj import engines
    from walker_mj.gait.gaitfile import default_gait
    from walker_mj.gait.robot_gait import as_robot_gait
    from walker_mj.provenance import stamp
    from walker_mj.sim.mujoco_settings import preset
    from walker_mj.validate.measures import _orbit_err, _tail

    g = as_robot_gait(default_gait())
    st = preset("matched")
    wide = st.replace(solimp=(st.solimp[0], st.solimp[1], 0.001, st.solimp[3], st.solimp[4]))
    run = engines.get("mujoco").run(g, 40, settings=wide, gains=g.default_gains)
    measured = _orbit_err(_tail(run, "period"), g.reference().period)
    refs = References(stamp(), outputs=list(committed()))
    assert suite._row(BY_NAME["walk_period"], measured, None, refs)["result"] == "fail", measured


def test_versions_table_is_generated_from_the_committed_outputs():
    """reports/versions/README.md's table equals scripts/versions_table.py's output (no stale or hand-edited row)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("versions_table", ROOT / "scripts" / "versions_table.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    text = (ROOT / "reports" / "versions" / "README.md").read_text()
    assert mod._replace(text, mod.table()) == text


@pytest.mark.slow
def test_full_suite_passes():
    """Every claim of the full suite passes on the installed engines (Drake's skip without the extra)."""
    doc = suite.run_suite(suite.select(full=True))
    failed = [(r["name"], r["measured"], r["committed"], r["message"]) for r in doc["claims"] if r["result"] == "fail"]
    assert not failed, failed


def test_an_older_single_start_is_checked_inside_the_ensembles_range():
    """A committed file from before the ensemble claims holds one start: it passes where it lies in the measured
    range (one member of it), and fails outside (a contact change)."""
    claim = BY_NAME["impact_dq_plus"]
    spread = (1.18, 2.17, 16)

    def result(committed_value):
        refs = References({"mujoco": "x", "drake": None}, outputs=[_output("x", None, {claim.name: committed_value})])
        return suite._row(claim, 1.68, None, refs, spread)

    assert result(1.66)["result"] == "pass" and "one start" in result(1.66)["message"]
    assert result(2.25)["result"] == "pass"  # within the range widened by the tolerance (0.12 of 0.99)
    assert result(3.1)["result"] == "fail"
