"""Issue 29 (items 3, 4, 7 and its error cases): measured provenance, one identity per output path,
schedulers refused by scheme, and sweep reports that read right.  Each case failed on fc2e620."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from walker_mj.cli.main import main
from walker_mj.gait.gaitfile import Gait
from walker_mj.provenance import STAMPED, stamp
from walker_mj.util import atomic
from walker_mj.util.machine import command_wall_time, cpu_model

ROOT = Path(__file__).resolve().parents[1]


def run(argv: list[str]) -> int:
    """``walker-mj argv`` in this process; a usage error's SystemExit becomes its code."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code)


def one_line(rc: int, err: str, *words: str, code: int = 2) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == code, (rc, err)
    assert len(lines) == 1 and "error: " in lines[0], lines
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


# ---------------------------------------------------------------------- provenance is measured
FIELDS = (*STAMPED, "python", "platform", "machine", "cpu")
"""The keys of a complete stamp (:func:`walker_mj.provenance.stamp`)."""

NOT_RECORDED = "not recorded"
"""The value of a stamp field whose run did not record it (a file made before the stamp existed): never a guess."""


def unrecorded(note: str) -> dict:
    """The stamp of a file whose run recorded no provenance: every field NOT_RECORDED, and ``note``."""
    return {**{k: NOT_RECORDED for k in FIELDS}, "note": note}


def stamp_problems(st) -> list[str]:
    """What keeps ``st`` from being a complete stamp (empty: it is one): a missing field, or a value
    that is neither a non-empty string nor ``None`` (a package that was not installed; the CPU,
    platform and Python are always recorded, as a reading or as NOT_RECORDED)."""
    if not isinstance(st, dict):
        return [f"no stamp (a dict is needed, not {type(st).__name__})"]
    problems = []
    for key in FIELDS:
        value = st.get(key, ...)
        if value is ...:
            problems.append(f"'{key}' missing")
        elif value is None and key in STAMPED:
            continue
        elif not isinstance(value, str) or not value.strip():
            problems.append(f"'{key}' is {value!r}")
    return problems


def _report_files() -> list[Path]:
    """Every committed JSON under reports/ except gait files (designs, read by the gait loader, which
    carry their design settings instead of a run stamp)."""
    out = []
    for path in sorted((ROOT / "reports").rglob("*.json")):
        doc = json.loads(path.read_text())
        try:
            Gait.from_dict(doc, str(path))
        except Exception:  # noqa: BLE001 - not a gait: a report
            out.append(path)
    return out


def test_every_committed_report_carries_a_complete_stamp():
    files = _report_files()
    assert len(files) >= 15 and any(f.name == "residual.json" for f in files)
    bad = {str(f.relative_to(ROOT)): stamp_problems(json.loads(f.read_text()).get("provenance")) for f in files}
    assert not {k: v for k, v in bad.items() if v}, bad


def test_every_committed_markdown_report_names_what_made_it():
    reports = sorted((ROOT / "reports").rglob("report.md"))
    assert len(reports) >= 7
    assert not [str(p.relative_to(ROOT)) for p in reports if "Made with " not in p.read_text()]


def test_stamp_problems_catches_missing_and_empty_fields():
    assert stamp_problems(stamp()) == []
    assert stamp_problems(unrecorded("old")) == []
    assert all(unrecorded("old")[k] == NOT_RECORDED for k in FIELDS)
    assert stamp_problems({**stamp(), "cpu": ""}) == ["'cpu' is ''"]
    assert stamp_problems({k: v for k, v in stamp().items() if k != "mujoco"}) == ["'mujoco' missing"]
    assert stamp_problems({**stamp(), "cpu": None}) == ["'cpu' is None"]  # a CPU is read, or said not recorded
    assert stamp_problems(None)


def test_committed_settings_maps_name_the_cpu_their_stamp_measured():
    """The map's CPU sentence agrees with its run's stamp (the hard-coded Intel Xeon default is gone)."""
    for name in ("settings_map", "settings_map_fine"):
        mp = json.loads((ROOT / "reports" / name / "settings_map.json").read_text())
        assert mp["cpu"].startswith(mp["provenance"]["cpu"]), (name, mp["cpu"])
        report = (ROOT / "reports" / name / "report.md").read_text()
        assert mp["cpu"] in report


def test_study_records_the_measured_cpu_and_the_commands_wall_time(monkeypatch, tmp_path, capsys):
    """No --cpu flag to invent a machine; the CPU is read here, the wall time is the whole command's."""
    import walker_mj.study.map_report as map_report
    import walker_mj.study.settings_map as settings_map

    seen = {}
    t_test = time.monotonic()
    since_start = command_wall_time()
    monkeypatch.setattr(settings_map, "run_map", lambda *a, **k: {"n_points": 1, "n_resumed": 0, "wall_time": 0.0})
    monkeypatch.setattr(map_report, "check_outputs", lambda out, force: None)

    def write(mp, out, force, clock):
        seen.update(mp, command_wall_time=clock())
        return Path(out) / "report.md"

    monkeypatch.setattr(map_report, "write_report", write)
    assert main(["study", "--quick", "--jobs", "1", "--out", str(tmp_path / "m"), "--quiet"]) == 0
    assert seen["cpu"].startswith(cpu_model())
    assert seen["command_wall_time"] >= since_start + (time.monotonic() - t_test) - 0.05
    capsys.readouterr()
    rc = run(["study", "--quick", "--cpu", "Intel Xeon", "--out", str(tmp_path / "n")])
    one_line(rc, capsys.readouterr().err, "--cpu")


def test_command_wall_time_counts_from_the_process_start():
    """The command's wall time includes the interpreter's start and imports: at least the time this
    test process has spent since walker_mj was imported."""
    from walker_mj.util import machine

    assert command_wall_time() >= time.monotonic() - machine._IMPORTED - 1e-3


# ---------------------------------------------------------------------- one identity per output path
def test_outputs_through_a_symlinked_folder_are_one_file(tmp_path, capsys):
    """``--out d/x.csv --traj e/x.csv`` with ``e -> d``: refused before any work, with or without --force."""
    (tmp_path / "d").mkdir()
    (tmp_path / "e").symlink_to(tmp_path / "d")
    for force in ([], ["--force"]):
        argv = ["simulate", "--steps", "1", "--out", str(tmp_path / "d/x.csv"), "--traj", str(tmp_path / "e/x.csv")]
        rc = main(argv + force)
        one_line(rc, capsys.readouterr().err, "e/x.csv", "the same file")
    assert list((tmp_path / "d").iterdir()) == []


def test_the_runs_own_file_is_never_said_to_have_appeared(tmp_path):
    """A second exclusive write onto a file this run published says so, not 'appeared while working'."""
    path = tmp_path / "x.json"
    with atomic.reservation_scope():
        atomic.atomic_write_json(path, {"a": 1}, force=False)
        with pytest.raises(atomic.OutputExistsError, match="already written by this run"):
            atomic.atomic_write_json(path, {"a": 2}, force=False)
    (tmp_path / "y.json").write_text("{}")
    with atomic.reservation_scope(), pytest.raises(atomic.OutputExistsError, match="appeared"):
        atomic._publish(Path(atomic._make_temporary(tmp_path / "y.json", ".json")), tmp_path / "y.json", True)
    assert json.loads(path.read_text()) == {"a": 1}


# ---------------------------------------------------------------------- schedulers
@pytest.mark.parametrize("address", ["inproc://x", "tls://127.0.0.1:1", "ucx://127.0.0.1:1"])
@pytest.mark.parametrize("command", [["study", "--quick"], ["sweep", "push"]])
def test_schedulers_dask_cannot_use_are_refused_by_scheme(tmp_path, capsys, command, address):
    out = tmp_path / "out"
    rc = run([*command, "--scheduler", address, "--out", str(out)])
    one_line(rc, capsys.readouterr().err, address.split("://")[0] + "://")
    assert not out.exists()


def _negate(x):
    return -x


def test_a_failed_start_leaves_no_journal(tmp_path):
    """A run that fails before its first result removes the header-only journal (and the folder made for it):
    the next plain run is not refused."""
    from walker_mj.runner.tasks import run_tasks

    journal = tmp_path / "new" / "points.jsonl"

    def boom(x):
        raise RuntimeError("no")

    with pytest.raises(RuntimeError):
        run_tasks(boom, [{"x": 1}, {"x": 2}], journal=journal, progress=False)
    assert not (tmp_path / "new").exists()
    assert run_tasks(_negate, [{"x": -1}], journal=journal, progress=False) == [1]
    assert journal.exists()  # a journal with results is kept (the caller removes it once published)


def test_study_prints_no_header_before_its_error_under_quiet(monkeypatch, tmp_path, capsys):
    import walker_mj.study.settings_map as settings_map
    from walker_mj.exceptions import WalkerError

    def refuse(*a, **k):
        raise WalkerError("cannot reach the Dask scheduler at tcp://127.0.0.1:1: timed out")

    monkeypatch.setattr(settings_map, "run_map", refuse)
    rc = main(["study", "--quick", "--quiet", "--scheduler", "tcp://127.0.0.1:1", "--out", str(tmp_path / "m")])
    one_line(rc, capsys.readouterr().err, "cannot reach")


# ---------------------------------------------------------------------- sweep reports
def _push_run(phase: float, impulse: float, status: str, steps: int = 10) -> dict:
    push = {"step": 2, "phase": phase, "impulse": impulse}
    return {"inputs": {"n_steps": 10, "push": push, "torque_limit": 58.2}, "status": status, "steps": steps}


def _push_runs() -> list[dict]:
    runs = []
    for sgn in (1.0, -1.0):
        for ph in (0.1, 0.5):
            runs += [_push_run(ph, sgn * 1.0, "saturated"), _push_run(ph, sgn * 2.0, "saturated")]
            runs.append(_push_run(ph, sgn * 3.0, "fell", 4))
    return runs


def test_push_table_gives_both_figures_and_says_none_when_nothing_walked():
    """Every run saturates: 'none' within the limit (not 0.00), 2.00 N s walked on at all."""
    from walker_mj.robust.sweeps import summarise, summary_lines

    lines = summary_lines("push", summarise("push", _push_runs()))
    assert "within the motor limit and at all" in lines[0]
    rows = [ln.split() for ln in lines[2:4]]
    assert rows == [["0.1", "none", "none", "2.00", "2.00"], ["0.5", "none", "none", "2.00", "2.00"]], lines


def test_push_map_colours_follow_the_statuses(tmp_path):
    """A saturated cell is orange, never the green of an ``ok`` run; a fall is red."""
    from matplotlib.colors import to_rgba

    from walker_mj.plots import plt
    from walker_mj.robust.sweep_plots import STATUS_COLOURS, plot_push

    runs = _push_runs()
    runs[0]["status"] = "ok"  # forward, phase 0.1, 1 N s
    fig = plot_push(plt, runs)
    ax = fig.axes[0]
    failed, walked = ax.images[0], ax.images[1]
    colour = lambda im, i, j: tuple(im.to_rgba(im.get_array()[i, j]))  # noqa: E731
    assert colour(walked, 0, 0) == to_rgba(STATUS_COLOURS["ok"])
    assert colour(walked, 1, 0) == to_rgba(STATUS_COLOURS["saturated"])
    assert colour(walked, 0, 1) == to_rgba(STATUS_COLOURS["saturated"])
    r, g, b, _ = colour(failed, 2, 0)
    assert r > 0.5 and r > 2 * g and r > 2 * b  # red
    plt.close(fig)


def test_sweep_header_states_the_limit_applied():
    from walker_mj.cli.cmd_sweep import applied_text
    from walker_mj.gait.gaitfile import default_gait
    from walker_mj.robust.sweeps import LIMIT_FACTOR, SweepSpec, design_peak
    from walker_mj.sim.mujoco_settings import resolve

    gait, settings = default_gait(), resolve({})
    text = applied_text("push", gait, SweepSpec(), settings)
    assert "torque limit none" not in text
    assert f"torque limit {LIMIT_FACTOR * design_peak(gait):g} N m" in text
    assert "torque limit 30 N m (as given)" in applied_text("push", gait, SweepSpec(torque_limit=30.0), settings)
    assert "swept" in applied_text("torque_limit", gait, SweepSpec(), settings)


def test_sweep_outputs_differ_per_controller():
    from walker_mj.robust.sweeps import output_paths

    fl, qp = output_paths("push", "out/sweeps"), output_paths("push", "out/sweeps", "clf-qp")
    assert not set(fl) & set(qp)
    assert fl[0].name == "sweep_push.json"


def test_a_sweep_whose_every_run_errors_exits_non_zero(monkeypatch, tmp_path, capsys):
    import walker_mj.cli.cmd_sweep as cmd_sweep

    def all_errors(kind, gait, spec, **kw):
        return {"runs": [{"status": "error", "steps": 0, "message": "bad plant"}] * 3}

    monkeypatch.setattr(cmd_sweep, "run_sweep", all_errors)
    rc = main(["sweep", "slope", "--n", "2", "--steps", "1", "--jobs", "1", "--quiet", "--out", str(tmp_path)])
    one_line(rc, capsys.readouterr().err, "every one of the 3 runs", "bad plant")


def test_sweep_prints_no_header_before_its_error_under_quiet(monkeypatch, tmp_path, capsys):
    import walker_mj.cli.cmd_sweep as cmd_sweep
    from walker_mj.exceptions import WalkerError

    def refuse(*a, **k):
        raise WalkerError("cannot reach the Dask scheduler at tcp://127.0.0.1:1: timed out")

    monkeypatch.setattr(cmd_sweep, "run_sweep", refuse)
    rc = main(["sweep", "slope", "--n", "2", "--steps", "1", "--quiet", "--out", str(tmp_path / "s")])
    one_line(rc, capsys.readouterr().err, "cannot reach")


# ---------------------------------------------------------------------- errors: one line, the documented code
def test_bad_models_folder_is_a_configuration_error(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("WALKER_MJ_MODELS", str(tmp_path / "nowhere"))
    rc = main(["simulate", "--steps", "1", "--quiet"])
    one_line(rc, capsys.readouterr().err, "configuration error", "WALKER_MJ_MODELS", "nowhere")


def test_mujoco_xml_error_is_one_line(monkeypatch, tmp_path, capsys):
    import shutil

    for name in ("scene.xml", "three_link_walker.xml"):
        shutil.copy(ROOT / "models" / name, tmp_path / name)
    robot = tmp_path / "three_link_walker.xml"
    robot.write_text(robot.read_text().replace("<worldbody>", '<worldbody><bogus a="1">', 1))
    monkeypatch.setenv("WALKER_MJ_MODELS", str(tmp_path))
    rc = main(["simulate", "--engine", "mujoco", "--steps", "1", "--quiet"])
    one_line(rc, capsys.readouterr().err, "XML")


def test_negative_timestep_in_scientific_notation_is_named(capsys):
    rc = run(["simulate", "--engine", "mujoco", "--timestep", "-1e-3"])
    one_line(rc, capsys.readouterr().err, "--timestep", "positive", "-1e-3")


@pytest.mark.parametrize(
    "kw", [{"torque_limit": float("nan")}, {"torque_limit": -1}, {"torque_limit": 0}, {"progress": 3}]
)
def test_simulate_refuses_bad_limits_and_progress_before_the_walk(kw):
    import walker_mj
    from walker_mj.exceptions import ArgumentError

    with pytest.raises(ArgumentError, match=next(iter(kw))):
        walker_mj.simulate(steps=1, **kw)


def test_compare_exits_1_when_an_engine_ended_early(monkeypatch, tmp_path, capsys):
    """A walk that ended before its first step is exit 1 (docs/cli.md), not 2 (bad input): the report is still
    written, with the run's status, and one stderr line names it; no 'nan' is printed for its missing figures."""
    import walker_mj.compare.registry_report as rr
    from walker_mj.walk.records import RunResult

    walk = rr.walk

    def ended(subject, case, steps, spec):
        if case.engine != "mujoco":
            return walk(subject, case, steps, spec)
        return RunResult("mujoco", "scuffed", "step 0: swing foot below the floor"), 0.1

    monkeypatch.setattr(rr, "walk", ended)
    rc = main(["compare", "--steps", "12", "--quiet", "--out", str(tmp_path / "c")])
    out, err = capsys.readouterr()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 1 and len(lines) == 1 and "mujoco (matched) scuffed (step 0" in lines[0], (rc, lines)
    assert "nan" not in out.lower() and "Traceback" not in err
    rows = json.loads((tmp_path / "c" / "metrics.json").read_text())["rows"]
    assert [(r["case"], r["status"], r["steps"]) for r in rows] == [
        ("ideal", "ok", 12),
        ("mujoco (matched)", "scuffed", 0),
    ]


def test_render_refuses_an_output_folder_that_does_not_exist(tmp_path, capsys):
    out = tmp_path / "no" / "dir" / "x.mp4"
    rc = main(["render", "--engine", "ideal", "--steps", "1", "--quiet", "--out", str(out)])
    one_line(rc, capsys.readouterr().err, "does not exist")
    assert not (tmp_path / "no").exists()


def test_render_creates_folders_under_out_only(tmp_path, monkeypatch):
    from walker_mj.cli.cmd_render import _refuse_missing_folder
    from walker_mj.exceptions import RenderError

    monkeypatch.chdir(tmp_path)
    _refuse_missing_folder("out/render/walk.mp4")  # the defaults' home: made when written
    _refuse_missing_folder("out/rabbit/x.mp4")
    _refuse_missing_folder("x.mp4")
    for bad in ("outs/x.mp4", str(tmp_path / "out" / "x.mp4"), "film/x.mp4"):
        with pytest.raises(RenderError, match="does not exist"):
            _refuse_missing_folder(bad)


def test_backend_failure_reason_is_cut_between_words():
    from walker_mj.render.backend import shorten

    text = "OpenGL: " + " ".join(["Check"] * 30) + " booleans and more"
    short = shorten(text, 60)
    assert len(short) <= 64 and short.endswith(" ...")
    assert all(w in ("OpenGL:", "Check", "...") for w in short.split()), short
    assert shorten("short reason\non two lines") == "short reason on two lines"


# ---------------------------------------------------------------------- compare and evaluate judge what was asked
def _row(status: str, message: str = "") -> dict:
    rel = None if status not in ("ok", "other_orbit", "saturated") else 0.001
    return {
        "status": status,
        "message": message,
        "n_steps": 12,
        "wall_s": 1.0,
        "rel": dict.fromkeys(("period", "step_length", "dq1_minus"), rel),
    }


@pytest.mark.parametrize(
    "mapped, defaults, code", [("ok", "other_orbit", 0), ("ok", "fell", 0), ("other_orbit", "ok", 3), ("fell", "ok", 1)]
)
def test_compare_judges_only_the_configurations_asked_for(monkeypatch, tmp_path, capsys, mapped, defaults, code):
    """Drake's defaults (a reference the report adds) are named when not ok but never set the exit code."""
    import walker_mj.compare.registry_report as rr
    import walker_mj.sim.drake_model as dm

    def row(case, status, judged=True):
        walked = status in ("ok", "other_orbit", "saturated")
        return {
            "case": case,
            "status": status,
            "message": "",
            "judged": judged,
            "steps": 12,
            "max_period_error": 0.001,
            "steady": {"period": 0.85 if walked else None},
            "rel": dict.fromkeys(("period", "step_length", "dq1_minus"), 0.001 if walked else None),
            "contact": "",
        }

    rows = [row("ideal", "ok"), row("mujoco (matched)", "ok"), row("drake (mapped)", mapped)]
    rows.append(row("drake (Drake defaults)", defaults, judged=False))
    monkeypatch.setattr(rr, "build_registry_report", lambda gait, out, spec, **kw: {"rows": rows, "headline": []})
    monkeypatch.setattr(dm, "require_drake", lambda: None)
    rc = main(["compare", "--engines", "ideal,mujoco,drake", "--steps", "12", "--quiet", "--out", str(tmp_path / "r")])
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert rc == code and len(err) == (0 if code == 0 and defaults == "ok" else 1), (rc, err)
    if defaults != "ok":
        assert f"not judged (a reference configuration, not asked for): drake (Drake defaults) {defaults}" in err[0]


def test_evaluate_ends_with_a_verdict_and_exits_3_without_an_orbit(tmp_path, capsys):
    from walker_mj.gait.gaitfile import default_gait

    assert main(["evaluate", "default"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("walker-mj: verdict: gait 'default' ok: periodic orbit")
    doc = default_gait().to_dict()
    n = len(doc["alpha"][0])
    doc["alpha"] = [[0.3] * n, [2.8] * n]  # legs that never cross: no periodic orbit
    path = tmp_path / "flat.json"
    path.write_text(json.dumps(doc))
    assert main(["evaluate", str(path)]) == 3
    out, err = capsys.readouterr()
    assert json.loads(out)["periodic_orbit_exists"] is False  # the JSON is still written in full
    assert "no periodic orbit" in err.strip().splitlines()[-1]


# ---------------------------------------------------------------------- docs say what is true
def test_docs_cite_the_literature_and_name_existing_modules():
    robots = (ROOT / "docs" / "robots.md").read_text()
    assert "planar_mujoco" not in robots
    assert "commands still run the three-link walker only" not in robots
    cited = [ROOT / "walker_mj" / "data" / "robots" / "rabbit.json", *(ROOT / "docs").glob("*.md")]
    cited += list((ROOT / "walker_mj").rglob("*.py"))
    assert not [str(p.relative_to(ROOT)) for p in cited if "issue 23" in p.read_text()]
