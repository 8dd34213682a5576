"""Reliability of the command line: bad input fails before any work with one clear line, outputs are
never overwritten without --force, runs are deterministic, early ends keep their status and data."""

import json
import subprocess
import sys

import numpy as np
import pytest

from walker_mj.cli.main import COMMANDS, build_parser, main
from walker_mj.gait.gaitfile import default_gait


def run_cli(argv, capsys):
    """Run ``walker-mj argv`` in-process; returns (exit code, stdout, stderr)."""
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse usage errors
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def assert_one_error_line(rc, err, *words):
    """Non-zero exit, exactly one non-empty stderr line naming the error, no traceback."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc not in (0, None), f"exit code {rc}"
    assert "Traceback" not in err
    assert len(lines) == 1, f"expected one error line, got {lines}"
    assert "error" in lines[0]
    for w in words:
        assert w in lines[0], f"{w!r} not in {lines[0]!r}"


# ---------------------------------------------------------------------- bad input files
@pytest.fixture
def bad_files(tmp_path):
    """Malformed and schema-violating gait and params files."""
    good = default_gait().to_dict()
    files = {}
    files["malformed"] = tmp_path / "malformed.json"
    files["malformed"].write_text('{"params": {"r": 1.0,')
    files["binary"] = tmp_path / "binary.json"
    files["binary"].write_bytes(b"\xff\xfe\x00garbage")
    schema = dict(good)
    del schema["alpha"]
    files["gait_missing_field"] = tmp_path / "gait_missing_field.json"
    files["gait_missing_field"].write_text(json.dumps(schema))
    shape = json.loads(json.dumps(good))
    shape["alpha"] = [[0.0, 1.0], [2.0]]
    files["gait_bad_shape"] = tmp_path / "gait_bad_shape.json"
    files["gait_bad_shape"].write_text(json.dumps(shape))
    neg = json.loads(json.dumps(good))
    neg["params"]["m"] = -5.0
    files["gait_bad_params"] = tmp_path / "gait_bad_params.json"
    files["gait_bad_params"].write_text(json.dumps(neg))
    files["params_negative"] = tmp_path / "params_negative.json"
    files["params_negative"].write_text(json.dumps({**good["params"], "m_torso": -1.0}))
    files["params_unknown"] = tmp_path / "params_unknown.json"
    files["params_unknown"].write_text(json.dumps({**good["params"], "mass": 3.0}))
    files["params_list"] = tmp_path / "params_list.json"
    files["params_list"].write_text("[1, 2, 3]")
    files["missing"] = tmp_path / "does_not_exist.json"
    return files


GAIT_CASES = ["malformed", "binary", "gait_missing_field", "gait_bad_shape", "gait_bad_params", "missing"]


def _gait_argv(command, path, tmp_path):
    """argv handing ``path`` as the gait to ``command`` (with outputs inside tmp_path)."""
    out = tmp_path / "out"
    return {
        "simulate": ["simulate", "--gait", path, "--json", out / "run.json"],
        "render": ["render", "--gait", path, "--out", out / "walk.mp4", "--steps", 1],
        "evaluate": ["evaluate", path],
        "sweep": ["sweep", "slope", "--gait", path, "--out", out, "--n", 2, "--jobs", 1],
        "view": ["view", "--gait", path, "--steps", 1],
        "compare": ["compare", "--gait", path, "--out", out, "--steps", 12],
    }.get(command)


@pytest.mark.parametrize("case", GAIT_CASES)
@pytest.mark.parametrize(
    "command", [c for c in ("simulate", "render", "evaluate", "sweep", "view", "compare") if c in COMMANDS]
)
def test_bad_gait_file_is_one_error_line_before_work(command, case, bad_files, tmp_path, capsys):
    """A malformed, schema-violating or missing gait file: one error line naming the file, exit 2, no output."""
    # 'view' needs a display for real work; with a bad gait it must fail on the gait first, display or not
    argv = _gait_argv(command, bad_files[case], tmp_path)
    rc, _, err = run_cli(argv, capsys)
    assert_one_error_line(rc, err, bad_files[case].name)
    assert rc == 2
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


@pytest.mark.parametrize("case", ["malformed", "binary", "params_negative", "params_unknown", "params_list", "missing"])
def test_bad_params_file_is_one_error_line(case, bad_files, tmp_path, capsys):
    """optimize --params with a malformed, schema-violating or missing file: one error line, exit 2, no output."""
    out = tmp_path / "g.json"
    rc, _, err = run_cli(["optimize", "--params", bad_files[case], "--out", out, "--quiet"], capsys)
    assert_one_error_line(rc, err)
    assert rc == 2 and not out.exists()


@pytest.mark.skipif("compare" not in COMMANDS, reason="no compare command")
@pytest.mark.parametrize("case", ["malformed", "binary", "params_list", "missing"])
def test_bad_contact_study_file_is_one_error_line(case, bad_files, tmp_path, capsys):
    """compare --study-json with a malformed, binary, schema-violating or missing file: one line, exit 2."""
    out = tmp_path / "report"
    rc, _, err = run_cli(["compare", "--study-json", bad_files[case], "--out", out, "--steps", 12], capsys)
    assert_one_error_line(rc, err, bad_files[case].name)
    assert rc == 2 and not out.exists()


def _subparsers():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return sub.choices


def _options(command):
    return {opt for a in _subparsers()[command]._actions for opt in a.option_strings}


def _required_positionals(command):
    """A valid value for each required positional argument of a command."""
    vals = []
    for a in _subparsers()[command]._actions:
        if not a.option_strings and a.dest not in ("help",) and a.nargs not in ("?", "*"):
            vals.append(a.choices[0] if a.choices else "default")
    return vals


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_rejects_negative_counts(command, tmp_path, capsys):
    """Every sub-command with a step/iteration count refuses a negative one on one line (exit 2)."""
    counts = [o for o in ("--steps", "--simulate", "--maxiter", "--n", "--jobs") if o in _options(command)]
    if not counts:
        pytest.skip(f"'{command}' takes no count")
    for opt in counts:
        argv = [command, *_required_positionals(command), opt, "-3"]
        rc, _, err = run_cli(argv, capsys)
        assert_one_error_line(rc, err, opt)
        assert rc == 2


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_rejects_unknown_engine_and_options(command, tmp_path, capsys):
    """An unknown engine (where there is --engine) and an unknown option give one error line, exit 2."""
    rc, _, err = run_cli([command, *_required_positionals(command), "--no-such-option"], capsys)
    assert_one_error_line(rc, err, "--no-such-option")
    if "--engine" in _options(command):
        argv = [command, *_required_positionals(command), "--engine", "bullet"]
        if "--out" in _options(command):
            argv += ["--out", tmp_path / ("x.mp4" if command == "render" else "x")]
        rc, _, err = run_cli(argv, capsys)
        assert_one_error_line(rc, err, "bullet")
        assert rc == 2


def test_subprocess_errors_have_no_traceback(bad_files, tmp_path):
    """As a real process (python -m walker_mj.cli.main): one stderr line, exit 2, no traceback."""
    for argv in (
        ["simulate", "--gait", str(bad_files["malformed"])],
        ["simulate", "--engine", "nope"],
        ["sweep", "slope", "--steps", "-1"],
    ):
        p = subprocess.run(
            [sys.executable, "-m", "walker_mj.cli.main", *argv],
            capture_output=True,
            text=True,
            cwd=tmp_path,
            timeout=120,
        )
        assert p.returncode == 2, p.stderr
        assert "Traceback" not in p.stderr
        assert len([ln for ln in p.stderr.splitlines() if ln.strip()]) == 1, p.stderr


# ---------------------------------------------------------------------- infeasible gaits, early ends
def _gait_file(tmp_path, name, edit):
    d = default_gait().to_dict()
    edit(d)
    path = tmp_path / name
    path.write_text(json.dumps(d))
    return path


def test_simulate_refuses_infeasible_gait(tmp_path, capsys):
    """A gait whose zero dynamics have no periodic orbit (evaluator verdict) is refused before simulating."""

    def lean(d):
        d["alpha"][1] = [a + 0.3 for a in d["alpha"][1]]  # torso 0.3 rad further back: no orbit

    path = _gait_file(tmp_path, "infeasible.json", lean)
    for engine in ("ideal", "mujoco"):
        out = tmp_path / f"{engine}.json"
        rc, stdout, err = run_cli(["simulate", "--engine", engine, "--gait", path, "--json", out], capsys)
        assert_one_error_line(rc, err, "infeasible")
        assert rc == 2 and not out.exists() and stdout == ""


@pytest.mark.parametrize("engine", ["ideal", "mujoco"])
def test_run_that_falls_ends_with_status_and_data(engine, tmp_path, capsys):
    """A gait started far too slowly falls at once: exit 1, one clear stderr error line, JSON with the status."""

    def slow(d):
        d["fixed_point"]["dq_minus"] = [0.3 * v for v in d["fixed_point"]["dq_minus"]]

    path = _gait_file(tmp_path, "slow.json", slow)
    out = tmp_path / "run.json"
    rc, stdout, err = run_cli(["simulate", "--engine", engine, "--gait", path, "--steps", 5, "--json", out], capsys)
    assert rc == 1 and "Traceback" not in err
    errors = [ln for ln in err.splitlines() if "error" in ln]
    assert len(errors) == 1 and "ended early" in errors[0]
    doc = json.loads(out.read_text())
    assert doc["status"] in ("fell", "scuffed", "no_impact", "diverged")
    assert doc["n_steps"] < 5 and doc["n_steps"] == len(doc["steps"]) and doc["message"]


def test_mujoco_divergence_is_a_status_with_data():
    """A non-finite state or an absurd one ends the MuJoCo run with a status, not an exception."""
    from walker_mj import engines
    from walker_mj.gait.robot_gait import as_robot_gait

    g = as_robot_gait(default_gait())
    q0, dq0 = g.post_impact_state()
    mujoco = engines.get("mujoco")
    r = mujoco.run(g, 3, gains=g.default_gains, start=(q0, dq0 * np.nan))
    assert r.status == "diverged" and r.n_steps == 0 and r.message
    r = mujoco.run(g, 3, gains=g.default_gains, start=(q0, dq0 * 1e3))
    assert r.status != "ok" and r.message
    assert len(r.traj["t"]) > 0 and np.all(np.isfinite(r.traj["q"]))


def test_ideal_divergence_is_a_status():
    """A non-finite initial state ends the ideal run with status 'diverged', not an exception."""
    from walker_mj import engines
    from walker_mj.gait.robot_gait import as_robot_gait

    g = as_robot_gait(default_gait())
    q0, dq0 = g.post_impact_state()
    r = engines.get("ideal").run(g, 3, gains=g.default_gains, start=(q0, dq0 * np.nan))
    assert r.status == "diverged" and r.n_steps == 0


# ---------------------------------------------------------------------- --force
def test_simulate_does_not_overwrite_without_force(tmp_path, capsys):
    """An existing --json output is refused (file untouched) and replaced only with --force."""
    out = tmp_path / "run.json"
    out.write_text("precious")
    rc, _, err = run_cli(["simulate", "--steps", 1, "--json", out], capsys)
    assert_one_error_line(rc, err, "--force")
    assert out.read_text() == "precious"
    rc, _, _ = run_cli(["simulate", "--steps", 1, "--json", out, "--force"], capsys)
    assert rc == 0 and json.loads(out.read_text())["n_steps"] == 1


@pytest.mark.parametrize("command", [c for c in ("demo", "render", "optimize", "sweep", "compare") if c in COMMANDS])
def test_existing_outputs_refused_without_force(command, tmp_path, capsys):
    """demo, render, optimize, sweep and compare refuse an existing output before any work (file untouched)."""
    argv, target = {
        "demo": (["demo", "--out", tmp_path, "--steps", 1], tmp_path / "ideal_metrics.json"),
        "render": (["render", "--out", tmp_path / "w.mp4", "--steps", 1], tmp_path / "w.mp4"),
        "optimize": (["optimize", "--out", tmp_path / "g.json", "--quiet"], tmp_path / "g.json"),
        "sweep": (["sweep", "slope", "--out", tmp_path, "--n", 2, "--jobs", 1], tmp_path / "sweep_slope.png"),
        "compare": (["compare", "--out", tmp_path, "--steps", 12], tmp_path / "metrics.json"),
    }[command]
    target.write_text("precious")
    rc, stdout, err = run_cli(argv, capsys)
    assert_one_error_line(rc, err, "--force")
    assert target.read_text() == "precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]


# ---------------------------------------------------------------------- determinism
@pytest.mark.parametrize("engine,steps", [("ideal", 2), ("mujoco", 4)])
def test_simulate_metrics_json_is_bit_identical(engine, steps, tmp_path, capsys):
    """The same simulate command twice writes byte-identical metrics JSON."""
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for out in (a, b):
        rc, _, _ = run_cli(["simulate", "--engine", engine, "--steps", steps, "--json", out], capsys)
        assert rc == 0
    assert a.read_bytes() == b.read_bytes()
    assert json.loads(a.read_text())["n_steps"] == steps


def test_sweep_json_is_bit_identical_across_runs_and_jobs(tmp_path, capsys):
    """walker-mj sweep torque_limit gives the same JSON bytes with 1 job and with 2 jobs."""
    for jobs in (1, 2):
        rc, stdout, _ = run_cli(
            [
                "sweep",
                "torque_limit",
                "--n",
                2,
                "--steps",
                2,
                "--jobs",
                jobs,
                "--quiet",
                "--out",
                tmp_path / f"j{jobs}",
            ],
            capsys,
        )
        assert rc == 0 and "lowest torque limit" in stdout
    assert (tmp_path / "j1" / "sweep_torque_limit.json").read_bytes() == (
        tmp_path / "j2" / "sweep_torque_limit.json"
    ).read_bytes()
    assert (tmp_path / "j1" / "sweep_torque_limit.png").stat().st_size > 0
