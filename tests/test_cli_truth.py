"""The command line tells the truth (issue 20): no dropped option, no contradicting message or figure,
no output that collides with, mixes into or outlives another."""

from __future__ import annotations

import errno
import json
import re
from pathlib import Path

import numpy as np
import pytest

from walker_mj.cli.main import main
from walker_mj.util import atomic

ROOT = Path(__file__).resolve().parents[1]


def one_line(rc: int, err: str, *words: str, code: int = 2) -> str:
    """Exit ``code``, no traceback, one stderr line 'walker-mj: error: ...' naming ``words``."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert "Traceback" not in err and rc == code, (rc, err)
    assert len(lines) == 1 and lines[0].startswith("walker-mj: error: "), lines
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def files_under(folder: Path) -> list[str]:
    """Every file and folder under ``folder`` (temporaries included), relative, sorted."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


# ---------------------------------------------------------------------- compare --engines ...,drake
def registry_row(case: str, status: str, rel: float | None, message: str = "", judged: bool = True) -> dict:
    """A row of the registry's report (walker_mj.compare.registry_report.row) as the command prints it."""
    walked = rel is not None
    return {
        "case": case,
        "status": status,
        "message": message,
        "judged": judged,
        "steps": 12,
        "max_period_error": abs(rel) if walked else 0.5,
        "steady": {"period": 0.85 if walked else None},
        "rel": dict.fromkeys(("period", "step_length", "dq1_minus"), rel),
        "contact": "",
    }


@pytest.fixture
def engines_call(monkeypatch):
    """Run ``compare --engines ideal,mujoco,drake`` with the report builder replaced by a recorder."""
    import walker_mj.compare.registry_report as rr
    import walker_mj.sim.drake_model as dm

    seen = {}

    def fake_build(gait, out, spec, progress=None, study=None):
        seen.update(spec=spec, gait=gait.name, out=Path(out), progress=progress)
        rows = [
            registry_row("ideal", "ok", 0.0),
            registry_row("mujoco (matched)", "ok", 0.001),
            registry_row("drake (mapped)", "other_orbit", -0.0209, "period -2.09 % from the ideal"),
            registry_row("drake (Drake defaults)", "fell", None, "fell at step 3", judged=False),
        ]
        return {"rows": rows, "headline": []}

    monkeypatch.setattr(rr, "build_registry_report", fake_build)
    monkeypatch.setattr(dm, "require_drake", lambda: None)

    def call(*argv):
        return main(["compare", "--engines", "ideal,mujoco,drake", "--steps", "12", *map(str, argv)]), seen

    return call


def test_compare_engines_passes_torque_limit_contact_and_quiet(engines_call, capsys, tmp_path):
    """--torque-limit and --contact reach the report; --quiet silences its progress."""
    rc, seen = engines_call(
        "--gait", "speed-0.40", "--torque-limit", 30, "--contact", "mujoco-default", "--quiet", "--out", tmp_path / "r"
    )
    err = capsys.readouterr().err
    spec = seen["spec"]
    assert spec.torque_limit == 30.0 and spec.settings.timestep == pytest.approx(0.002)  # MuJoCo's default timestep
    assert spec.settings.name.startswith("mujoco-default") and seen["gait"] == "speed-0.40"
    assert "--torque-limit 30" in spec.command and "--contact mujoco-default" in spec.command
    seen["progress"]("a progress line")
    assert "[compare]" not in err and "a progress line" not in capsys.readouterr().err
    assert rc == 3  # Drake mapped other_orbit; Drake defaults (not asked for) is not judged


def test_compare_engines_exit_says_why_and_prints_the_reports_numbers(engines_call, capsys, tmp_path):
    """The exit code judges the configurations asked for (Drake mapped other_orbit: 3), one line names each
    run that is not ok, the unasked Drake defaults as not judged; an other-orbit row keeps its -2.09 %."""
    rc, _ = engines_call("--out", tmp_path / "r", "--quiet")
    out, err = capsys.readouterr()
    assert rc == 3
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "drake (mapped) other_orbit" in lines[0], lines
    assert "not judged" in lines[0] and lines[0].index("not judged") < lines[0].index("Drake defaults) fell"), lines
    mapped = next(ln for ln in out.splitlines() if ln.startswith("drake (mapped)"))
    assert "-2.09 %" in mapped, mapped
    defaults = next(ln for ln in out.splitlines() if ln.startswith("drake (Drake defaults)"))
    assert "—" in defaults and "nan" not in defaults.lower()


# ---------------------------------------------------------------------- simulate's outputs
def test_simulate_writes_no_plots_unasked_and_repeats(monkeypatch, tmp_path, capsys):
    """`simulate --steps 3` writes nothing; the identical second call succeeds too."""
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "--steps", "3", "--quiet"]) == 0
    assert main(["simulate", "--steps", "3", "--quiet"]) == 0
    assert files_under(tmp_path) == []
    assert main(["simulate", "--steps", "1", "--quiet", "--plots", "p"]) == 0
    assert files_under(tmp_path) == ["p", "p/ideal_joints.png", "p/ideal_phase.png"]
    capsys.readouterr()


@pytest.mark.parametrize(
    "engine,flags",
    [
        ("ideal", ["--contact", "mujoco-default"]),
        ("ideal", ["--friction", "1e-4", "--timestep", "0.01"]),
        ("drake", ["--friction", "1e-4"]),
    ],
)
def test_simulate_refuses_mujoco_settings_for_other_engines(engine, flags, tmp_path, capsys):
    """MuJoCo settings with --engine ideal/drake: one line naming the flags, exit 2, nothing written."""
    rc = main(["simulate", "--engine", engine, "--steps", "1", "--out", str(tmp_path / "r.json"), *flags])
    one_line(rc, capsys.readouterr().err, *[f for f in flags if f.startswith("--")], f"the {engine} engine")
    assert files_under(tmp_path) == []


def test_render_and_sweep_basin_refuse_unused_mujoco_settings(tmp_path, capsys):
    """render --engine ideal and sweep basin refuse MuJoCo settings the same way (one line, exit 2)."""
    rc = main(["render", "--engine", "ideal", "--friction", "0.5", "--out", str(tmp_path / "w.mp4")])
    one_line(rc, capsys.readouterr().err, "--friction", "ideal engine")
    rc = main(["sweep", "basin", "--contact", "mujoco-default", "--out", str(tmp_path / "s")])
    one_line(rc, capsys.readouterr().err, "--contact", "sweep basin")
    assert files_under(tmp_path) == []


# ---------------------------------------------------------------------- settings names
def test_settings_carry_one_name():
    """A field changed twice is named once; the shipped settings have one name however reached."""
    from walker_mj.sim.mujoco_sim import mujoco_settings
    from walker_mj.params import WalkerParams
    from walker_mj.sim.mujoco_settings import MujocoSettings, preset, settings_name
    from walker_mj.sim.mujoco_settings import resolve

    st = resolve(preset("mujoco-default").replace(torque_limit=30.0), params=WalkerParams(), torque_limit=30.0)
    assert st.name == "mujoco-default+torque_limit"
    assert MujocoSettings.from_mjcf().name == preset("matched").name == mujoco_settings(None)[0].name == "matched"
    assert preset("matched").replace(friction=2.0).name == "matched"  # the value did not change
    assert settings_name("matched+timestep", ["friction", "timestep"]) == "matched+friction,timestep"


def test_simulate_and_compare_name_the_same_settings_alike(capsys, tmp_path):
    """simulate and compare print the same name for the same --torque-limit settings."""
    from walker_mj.cli.main import build_parser
    from walker_mj.cli.mujoco_args import settings_from_args

    parser = build_parser()
    names = {
        cmd[0]: settings_from_args(parser.parse_args([*cmd, "--torque-limit", "30"])).name
        for cmd in (["simulate"], ["compare"], ["render"], ["sweep", "slope"])
    }
    assert set(names.values()) == {"matched+torque_limit"}, names
    rc = main(["simulate", "--engine", "mujoco", "--steps", "1", "--torque-limit", "30"])
    err = capsys.readouterr().err
    assert rc in (0, 1, 3) and "MuJoCo settings (matched+torque_limit)" in err, err


# ---------------------------------------------------------------------- figures and figures' numbers
def _offsets(fig) -> list[str]:
    fig.canvas.draw()
    return [
        a.get_offset_text().get_text()
        for ax in fig.axes
        for a in (ax.xaxis, ax.yaxis)
        if a.get_offset_text().get_text()
    ]


def test_figures_have_no_offset_tick_labels():
    """Under the package's figure style a step length varying by 5e-5 around 0.5088 m is labelled 0.5088..., never
    '+5.088e-1' and 0.00000."""
    import walker_mj.plots as plots

    fig, ax = plots.plt.subplots()
    ax.plot(np.arange(10), 0.5088 + 5e-6 * np.arange(10))
    assert _offsets(fig) == []
    labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
    plots.plt.close(fig)
    assert all(re.fullmatch(r"0\.508\d+", lab.replace("\u2212", "-")) for lab in labels), labels


def test_gait_default_figure_has_a_legend_for_both_axes(monkeypatch, tmp_path):
    """gait_default.png's friction-ratio / Fy panel names both curves in one legend; no offset labels."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_gait_library", ROOT / "scripts" / "make_gait_library.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    figs = {}
    monkeypatch.setattr(mod, "_save", lambda fig, path: figs.setdefault(Path(path).name, fig))
    mod.draw_gait_figures(tmp_path)
    fig = figs["gait_default.png"]
    ratio = next(ax for ax in fig.axes if ax.get_ylabel() == "friction ratio")
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None] + fig.legends
    entries = [{t.get_text() for t in leg.get_texts()} for leg in legends]
    assert any({"Fx/Fy stance", "Fy"} <= e for e in entries), entries
    twins = [ax for ax in fig.axes if ax.bbox.bounds == ratio.bbox.bounds and ax.get_legend() is not None]
    assert any({"Fx/Fy stance", "Fy"} <= {t.get_text() for t in ax.get_legend().get_texts()} for ax in twins)
    assert _offsets(fig) == []
    steps = next(ax for ax in figs["gait_seed.png"].axes if ax.get_xlabel() == "step")
    ticks = [t for t in steps.get_xticks() if steps.get_xlim()[0] <= t <= steps.get_xlim()[1]]
    assert ticks and all(float(t).is_integer() for t in ticks), ticks  # steps are counts


def test_optimize_log_ends_with_the_summarys_cost(tmp_path, capsys):
    """optimize's last log line that states a cost states the costs (per step, per metre) its gait file states, at
    the same rounding."""
    rc = main(["optimize", "--out", str(tmp_path / "g.json")])
    err = capsys.readouterr().err
    log = [ln for ln in err.splitlines() if ln.startswith("[optimize] ") and " cost " in ln]
    assert rc == 0 and log, err
    stored = json.loads((tmp_path / "g.json").read_text())["metrics"]
    for key, pattern, digits in (
        ("cost_per_step", r": cost ([0-9.]+) ", 4),
        ("cost_per_distance", r"\(([0-9.]+) per m\)", 3),
    ):
        assert re.search(pattern, log[-1]).group(1) == f"{stored[key]:.{digits}f}", (key, log[-1])


# ---------------------------------------------------------------------- outputs never collide or mix
def test_two_outputs_naming_one_file_are_refused(tmp_path, capsys):
    """--out x.csv --traj x.csv (or --plots inside --out): one line, exit 2, before any work, no file."""
    rc = main(["simulate", "--steps", "1", "--out", str(tmp_path / "x.csv"), "--traj", str(tmp_path / "x.csv")])
    one_line(rc, capsys.readouterr().err, "x.csv", "named twice")
    rc = main(["simulate", "--steps", "1", "--out", str(tmp_path / "a.json"), "--plots", str(tmp_path / "a.json")])
    one_line(rc, capsys.readouterr().err, "a.json", "overlap")
    assert files_under(tmp_path) == []


def test_long_legal_output_name_is_written(tmp_path, capsys):
    """A 250-byte file name (legal: NAME_MAX is 255) is written; its temporary's name is not longer."""
    out = tmp_path / ("r" * 245 + ".json")
    assert main(["simulate", "--steps", "1", "--quiet", "--out", str(out)]) == 0, capsys.readouterr().err
    assert json.loads(out.read_text())["n_steps"] == 1
    assert files_under(tmp_path) == [out.name]


def _old_report(folder: Path) -> None:
    (folder / "figures").mkdir(parents=True)
    (folder / "report.md").write_text("old report")
    (folder / "figures" / "a.png").write_text("old figure")
    (folder / "notes.txt").write_text("the user's own file")


@pytest.mark.parametrize("failure", [KeyboardInterrupt, OSError(errno.ENOSPC, "No space left on device")])
def test_staged_report_folder_is_published_whole_or_not_at_all(tmp_path, failure):
    """A report rewritten with force and stopped midway (interrupt, full disk) leaves the old one as it was."""
    out = tmp_path / "report"
    _old_report(out)
    before = {p: (out / p).read_text() for p in ("report.md", "figures/a.png", "notes.txt")}
    with pytest.raises((KeyboardInterrupt, atomic.OutputError)):
        with atomic.staged_folder(out, force=True) as stage:
            atomic.atomic_write_text(stage / "report.md", "new report")
            raise failure
    assert {p: (out / p).read_text() for p in before} == before
    assert files_under(tmp_path) == [
        "report",
        "report/figures",
        "report/figures/a.png",
        "report/notes.txt",
        "report/report.md",
    ]
    with atomic.staged_folder(out, force=True) as stage:
        atomic.atomic_write_text(stage / "report.md", "new report")
        atomic.atomic_write_text(stage / "figures" / "a.png", "new figure")
    assert [(out / p).read_text() for p in before] == ["new report", "new figure", "the user's own file"]
    assert files_under(tmp_path) == [
        "report",
        "report/figures",
        "report/figures/a.png",
        "report/notes.txt",
        "report/report.md",
    ]


def test_folder_killed_while_moving_is_marked_incomplete(monkeypatch, tmp_path):
    """A run stopped between two of its files' renames leaves the folder marked '.incomplete'."""
    out = tmp_path / "report"
    _old_report(out)
    real, moved = atomic._publish, []

    def stop_after_one(tmp, path, exclusive):
        if moved:
            raise KeyboardInterrupt
        moved.append(path)
        real(tmp, path, exclusive)

    with pytest.raises(KeyboardInterrupt):
        with atomic.staged_folder(out) as stage:
            atomic.atomic_write_text(stage / "figures" / "a.png", "new figure")
            atomic.atomic_write_text(stage / "report.md", "new report")
            monkeypatch.setattr(atomic, "_publish", stop_after_one)  # the moves into place stop after one
    assert len(moved) == 1
    assert (out / atomic.INCOMPLETE).is_file()
    assert not [p for p in tmp_path.rglob("*") if p.name.startswith(atomic.TEMP_PREFIX)]


@pytest.mark.slow  # the default suite stays under 5 minutes; run with -m slow
def test_sweep_error_after_its_runs_leaves_no_json(monkeypatch, tmp_path, capsys):
    """A sweep whose figure fails leaves neither its JSON nor a temporary (both files, or neither)."""
    import walker_mj.robust.sweeps as sw
    from walker_mj.gait.gaitfile import default_gait

    def broken_plot(*a, **k):
        raise RuntimeError("figure failed")

    monkeypatch.setattr(sw, "plot_sweep", broken_plot)
    with pytest.raises(RuntimeError, match="figure failed"):
        sw.run_sweep(
            "push", default_gait(), sw.SweepSpec(n=2, steps=2), jobs=1, out=tmp_path / "s", progress=False, stream=None
        )
    assert files_under(tmp_path) == []  # not even the folder it would have created


@pytest.mark.slow
def test_compare_engines_torque_limit_holds_in_every_engine(tmp_path, capsys):
    """compare --engines ideal,mujoco,drake --torque-limit 30: the report records it and no engine's peak exceeds it."""
    pytest.importorskip("pydrake.all")
    from walker_mj.cli.cmd_compare import report_outputs

    out = tmp_path / "r"
    argv = ["compare", "--engines", "ideal,mujoco,drake", "--steps", "12", "--torque-limit", "30", "--quiet"]
    rc = main([*argv, "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 0 and err == "" or rc in (1, 3) and len(err.strip().splitlines()) == 1, (rc, err)
    m = json.loads((out / "metrics.json").read_text())
    assert m["spec"]["torque_limit"] == 30.0
    runs = json.loads((out / "runs.json").read_text())["runs"]
    peaks = {k: max(s["peak_torque"] for s in r["steps"]) for k, r in runs.items() if r["steps"]}
    assert len(peaks) == 4 and max(peaks.values()) <= 30.0 * (1 + 1e-9), peaks
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()) == sorted(report_outputs())
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_simulate_drake_honours_the_torque_limit(capsys):
    """simulate --engine drake --torque-limit 30 (the help says: every engine): no step's peak exceeds 30 N m."""
    pytest.importorskip("pydrake.all")
    rc = main(["simulate", "--engine", "drake", "--steps", "2", "--torque-limit", "30", "--quiet"])
    out, err = capsys.readouterr()
    assert "no torque limit" not in err and rc in (0, 1, 3), err  # 3: walked every step, saturated
    peaks = [float(ln.split()[5]) for ln in out.splitlines() if re.match(r"\s+\d+\s", ln)]
    assert len(peaks) == 2 and max(peaks) <= 30.0 + 5e-3 and "motor torque limit: 30 N m" in out, out
