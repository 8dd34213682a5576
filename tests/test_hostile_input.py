"""Hostile input (issue 20): unbounded work refused, no tracebacks, nothing silently accepted.

Command-line cases run as processes with a time limit (a hang fails the case): exit code 2,
one ``walker-mj: error:`` line naming the cause, no traceback, no output written.  API cases
check the exception type and that the message names the argument.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from test_hostile import cli, one_error_line, py, write_gait

import walker_mj
from walker_mj.gait.library import three_link_file
from walker_mj.exceptions import ArgumentError, ArgumentTypeError, SimulationError
from walker_mj.util.limits import MAX_STEPS, max_jobs

SIM = ["simulate", "--engine", "mujoco", "--steps", "1", "--no-plots", "--quiet", "--out", "run.json"]
"""A one-step MuJoCo walk writing run.json (so 'no output written' can be checked)."""


class Done:
    """An in-process command's outcome, shaped like subprocess.CompletedProcess for :func:`one_error_line`."""

    def __init__(self, returncode: int, stdout: str, stderr: str) -> None:
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def main_in_process(argv, tmp_path: Path, monkeypatch, capsys) -> Done:
    """Run ``walker-mj argv`` in this process from ``tmp_path`` (for cases that cannot hang even unfixed)."""
    from walker_mj.cli.main import main

    monkeypatch.chdir(tmp_path)
    capsys.readouterr()
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return Done(code, out.out, out.err)


def refused(p, tmp_path: Path, *words: str) -> str:
    """One error line naming ``words``, exit 2, and no run.json written."""
    line = one_error_line(p, *words)
    assert not (tmp_path / "run.json").exists()
    return line


# ---------------------------------------------------------------- unbounded work
@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--steps", "1000000000", "--no-plots"],
        ["sweep", "slope", "--steps", "1000000000"],
        pytest.param(["study", "--steps", "1000000000"], marks=pytest.mark.slow),
        pytest.param(["compare", "--steps", "1000000000"], marks=pytest.mark.slow),
        pytest.param(["evaluate", "--simulate", "1000000000"], marks=pytest.mark.slow),
        pytest.param(["render", "--steps", "1000000000", "--out", "v.mp4"], marks=pytest.mark.slow),
    ],
)
def test_absurd_step_counts_are_refused_at_once(argv, tmp_path):
    """--steps 1e9 (any command) is refused before any work with one line naming the bound, within 30 s."""
    p = cli(argv, tmp_path, timeout=30)
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    assert f"at most {MAX_STEPS}" in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert not any(tmp_path.iterdir())


def test_tiny_timestep_is_refused_with_the_estimate(tmp_path):
    """--timestep 1e-9 (a walk of years) is refused at once, naming the timestep and the estimated time."""
    refused(cli([*SIM, "--timestep", "1e-9"], tmp_path, timeout=30), tmp_path, "timestep 1e-09", "physics steps", " h")


def test_tiny_timestep_refused_by_the_api():
    """simulate(engine='mujoco', settings={'timestep': 1e-9}) raises ArgumentError naming the timestep."""
    with pytest.raises(ArgumentError, match="timestep 1e-09"):
        walker_mj.simulate(engine="mujoco", steps=1, settings={"timestep": 1e-9})


def test_sweep_with_tiny_timestep_refused_before_workers(tmp_path):
    """A sweep whose walks cannot finish is refused with one line, not run as a sweep of 'error' runs."""
    p = cli(["sweep", "slope", "--n", "2", "--timestep", "1e-6", "--out", "sw", "--quiet"], tmp_path, timeout=30)
    one_error_line(p, "timestep 1e-06")
    assert not (tmp_path / "sw" / "sweep_slope.json").exists()


def test_huge_impratio_ends_as_diverged(tmp_path):
    """impratio 1e300 makes MuJoCo reset its data at the first period: the walk ends 'diverged' within the
    time limit (it looped for ever: the clock reset to 0 at t = 0 was not seen)."""
    run = walker_mj.simulate(engine="mujoco", steps=1, settings={"impratio": 1e300})
    assert run.status == "diverged" and "reset" in run.message and run.n_steps == 0


def special_file(kind: str, tmp_path: Path) -> Path:
    """A FIFO in ``tmp_path`` (``kind`` "fifo") or ``/dev/zero`` ("zero")."""
    if kind == "zero":
        return Path("/dev/zero")
    path = tmp_path / "x.json"
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("kind", ["fifo", "zero"])
def test_settings_file_that_is_not_a_regular_file_is_refused(kind, tmp_path):
    """--settings FIFO (blocked for ever) or /dev/zero (read without end): one line saying what it is."""
    path = special_file(kind, tmp_path)
    what = "FIFO" if kind == "fifo" else "character device"
    refused(
        cli([*SIM, "--settings", path], tmp_path, timeout=30), tmp_path, "settings file", what, "not a regular file"
    )


@pytest.mark.parametrize("kind", ["fifo", "zero"])
def test_gait_that_is_not_a_regular_file_says_what_it_is(kind, tmp_path):
    """A FIFO or /dev/zero given as the gait is reported as such, not as 'does not exist'."""
    path = special_file(kind, tmp_path)
    line = refused(cli([*SIM, "--gait", path], tmp_path, timeout=30), tmp_path, "not a regular file")
    assert "does not exist" not in line


def test_oversized_json_file_is_refused_unread(tmp_path, monkeypatch, capsys):
    """A settings file above the size cap is refused by its size, before it is read."""
    from walker_mj.util.jsonfile import MAX_FILE_BYTES

    path = tmp_path / "big.json"
    with open(path, "wb") as fh:
        fh.truncate(MAX_FILE_BYTES + 1)  # sparse: no disk used
    refused(main_in_process([*SIM, "--settings", path], tmp_path, monkeypatch, capsys), tmp_path, "too large")


def test_run_tasks_starts_no_more_processes_than_tasks(monkeypatch):
    """run_tasks(jobs=64) on 2 tasks asks for a cluster of 2 workers (a local cluster starts all it is asked for:
    64 processes for 2 tasks), and the tasks still run in workers."""
    pytest.importorskip("distributed")
    from walker_mj.runner import tasks as runner_tasks

    asked = []
    real = runner_tasks.dask_client
    monkeypatch.setattr(runner_tasks, "dask_client", lambda jobs, **kw: asked.append(jobs) or real(jobs, **kw))
    pids = runner_tasks.run_tasks(os.getpid, [{}, {}], jobs=64, progress=False)
    assert asked == [2] and os.getpid() not in pids


def test_absurd_jobs_refused(tmp_path):
    """--jobs above JOBS_PER_CPU x the CPU count is one line naming the bound."""
    p = cli(["sweep", "slope", "--n", "2", "--jobs", str(max_jobs() + 1)], tmp_path, timeout=30)
    assert p.returncode == 2 and f"at most {max_jobs()}" in p.stderr and "Traceback" not in p.stderr


# ---------------------------------------------------------------- tracebacks
@pytest.mark.parametrize(
    "flag_or_file",
    [
        ["--noslip", "99999999999999999999999"],
        {"noslip_iterations": 1e300},
        "[" * 100_000,
        '{"noslip_iterations": ' + "1" * 5000 + "}",
    ],
)
def test_settings_that_raised_are_one_line(flag_or_file, tmp_path, monkeypatch, capsys):
    """A huge noslip (flag or file), 100 000 nested brackets or a 5000-digit integer: one line, exit 2."""
    if isinstance(flag_or_file, list):
        extra = flag_or_file
    else:
        path = tmp_path / "s.json"
        path.write_text(flag_or_file if isinstance(flag_or_file, str) else json.dumps(flag_or_file))
        extra = ["--settings", path]
    refused(main_in_process([*SIM, *extra], tmp_path, monkeypatch, capsys), tmp_path)


@pytest.mark.parametrize("value", [0, None, -40.0, "38"])
def test_sweep_refuses_a_bad_design_peak(value, tmp_path, monkeypatch, capsys):
    """A gait whose metrics.max_torque_motor is 0, null, negative or a string: sweep refuses it with one line
    (it raised, or ran every walk as 'error' and exited 0)."""
    path = write_gait(tmp_path / "g.json", lambda d: d["metrics"].__setitem__("max_torque_motor", value))
    p = main_in_process(
        ["sweep", "slope", "--n", "2", "--gait", path, "--out", "sw", "--quiet"], tmp_path, monkeypatch, capsys
    )
    one_error_line(p, "max_torque_motor")
    assert not (tmp_path / "sw").exists() or not any((tmp_path / "sw").iterdir())


def _bad_gl_env() -> dict:
    return {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1]), "MUJOCO_GL": "nonsense"}


def test_bad_mujoco_gl_does_not_stop_physics(tmp_path):
    """MUJOCO_GL=nonsense: walker_mj still reads the MJCF's settings (MuJoCo's physics, nothing drawn);
    render refuses it in one line, writing nothing."""
    p = py(
        "import walker_mj; from walker_mj.sim.mujoco_settings import default_settings; "
        "print(default_settings().timestep)",
        tmp_path,
        env=_bad_gl_env(),
    )
    assert p.returncode == 0 and float(p.stdout) > 0, p.stderr
    p = cli(["render", "--steps", "1", "--out", "v.mp4", "--quiet"], tmp_path, env=_bad_gl_env())
    one_error_line(p, "MUJOCO_GL='nonsense'")
    assert not (tmp_path / "v.mp4").exists()


@pytest.mark.slow
def test_ideal_simulate_ignores_a_bad_mujoco_gl(tmp_path):
    """MUJOCO_GL=nonsense does not stop `simulate --engine ideal`, which renders nothing."""
    p = cli(["simulate", "--engine", "ideal", "--steps", "1", "--no-plots", "--quiet"], tmp_path, env=_bad_gl_env())
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr


# ---------------------------------------------------------------- silently accepted or unclear
@pytest.mark.parametrize(
    "settings", [{"solref": [True, True]}, {"solref": ["0.02", 1]}, {"solimp": ["0.9", 0.95, 0.001, 0.5, 2]}]
)
def test_settings_file_numbers_must_be_numbers(settings, tmp_path, monkeypatch, capsys):
    """Strings and booleans in a settings file are refused naming the setting (as a gait file's are)."""
    path = tmp_path / "s.json"
    path.write_text(json.dumps(settings))
    refused(
        main_in_process([*SIM, "--settings", path], tmp_path, monkeypatch, capsys),
        tmp_path,
        "s.json",
        next(iter(settings)),
    )


@pytest.mark.parametrize(
    "steps,kind",
    [
        (2.5, ArgumentTypeError),
        ("3", ArgumentTypeError),
        (True, ArgumentTypeError),
        (MAX_STEPS + 1, ArgumentError),
        (10**9, ArgumentError),
    ],
)
def test_api_steps_named(steps, kind):
    """simulate(steps=...) of a non-integer or an absurd count raises a TypeError/ValueError naming 'steps'."""
    with pytest.raises(kind, match="steps"):
        walker_mj.simulate(steps=steps)
    assert issubclass(ArgumentTypeError, TypeError) and issubclass(ArgumentError, ValueError)


@pytest.mark.parametrize(
    "engine,settings,kind,words",
    [
        ("mujoco", {"timestepp": 1e-3}, ArgumentError, ("settings", "'timestepp'", "did you mean 'timestep'")),
        ("mujoco", [1, 2], ArgumentTypeError, ("settings", "mapping")),
        ("ideal", {"rtoll": 1e-6}, ArgumentError, ("settings", "did you mean 'rtol'")),
        ("ideal", {"mu": -1}, ArgumentError, ("settings", "'mu'")),
        ("ideal", [1, 2], ArgumentTypeError, ("settings",)),
        ("mujoco", {"friction": -1}, ArgumentError, ("settings", "friction")),
    ],
)
def test_api_settings_named(engine, settings, kind, words):
    """A misspelt setting (with the close name), a list, mu = -1 or a negative friction name the argument."""
    with pytest.raises(kind) as err:
        walker_mj.simulate(engine=engine, steps=1, settings=settings)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def test_api_gains_as_a_pair():
    """gains=(kp, kd) walks as Gains(kp, kd) does; a bad pair or another type names 'gains'."""
    from walker_mj.gait.gains import Gains

    a = walker_mj.simulate(steps=1, gains=(3200, 320))
    b = walker_mj.simulate(steps=1, gains=Gains(3200, 320))
    assert a.status == b.status == "ok" and abs(a.steps[0].period - b.steps[0].period) < 1e-12
    with pytest.raises(ArgumentError, match="gains"):
        walker_mj.simulate(steps=1, gains=(3200, -1))
    with pytest.raises(ArgumentTypeError, match="gains"):
        walker_mj.simulate(steps=1, gains="high")


def test_api_controller_by_name():
    """controller='pd' walks PD tracking of the gait (it ran a str as a function and ended 'diverged');
    an unknown name or a non-callable names 'controller'."""
    from walker_mj.control.pd import PDController

    run = walker_mj.simulate(steps=2, controller="pd")
    ref = walker_mj.simulate(steps=2, controller=PDController(three_link_file(None, "default").vc))
    assert run.status == ref.status and run.n_steps == ref.n_steps == 2
    assert abs(run.steps[-1].period - ref.steps[-1].period) < 1e-12
    with pytest.raises(ArgumentError, match="controller"):
        walker_mj.simulate(steps=1, controller="lqr")
    with pytest.raises(ArgumentTypeError, match="controller"):
        walker_mj.simulate(steps=1, controller=42)


@pytest.mark.parametrize("kwargs,words", [({"speed": "fast"}, ("speed",)), ({"clearence": 0.05}, ("clearance",))])
def test_api_optimize_arguments_named(kwargs, words):
    """optimize(speed='fast') or a misspelt field: a ValueError naming it (and the close name), before work."""
    with pytest.raises(ArgumentError) as err:
        walker_mj.optimize(maxiter=1, **kwargs)
    assert all(w in str(err.value) for w in words), str(err.value)


def test_settings_type_rule_matches_gait_files():
    """MujocoSettings refuses what a gait file refuses (bool, str) and keeps numpy numbers."""
    import numpy as np

    from walker_mj.sim.mujoco_settings import default_settings

    st = default_settings()
    assert st.replace(solref=np.array([0.02, 1.0])).solref == (0.02, 1.0)
    for bad in ([True, True], ["0.02", "1"], "0.02 1", [0.02]):
        with pytest.raises(SimulationError, match="solref"):
            st.replace(solref=bad)
    with pytest.raises(SimulationError, match="noslip_iterations"):
        st.replace(noslip_iterations=10**23)


def test_depth_scan_ignores_brackets_in_strings():
    """The nesting-depth cap counts brackets outside strings only (escaped quotes included)."""
    from walker_mj.util.jsonfile import nesting_depth

    assert nesting_depth(json.dumps({"a": ['x]]]"[[[[', [1]]})) == 3
    assert nesting_depth("[" * 1000 + "]" * 1000) == 1000
    assert nesting_depth('"\\\\"') == 0


def test_evaluate_of_zero_coefficient_gait_is_standard_json(tmp_path):
    """A gait with all Bezier coefficients 0 (it walks nowhere) is evaluated without a traceback (it divided by
    its zero step length): every non-finite figure is null, listed under non_finite, and no orbit is claimed."""
    path = write_gait(tmp_path / "g.json", lambda d: d.__setitem__("alpha", [[0.0] * len(d["alpha"][0])] * 2))
    p = cli(["evaluate", path], tmp_path)
    assert "Traceback" not in p.stderr and p.returncode in (0, 1, 3), p.stderr
    doc = json.loads(p.stdout)
    assert doc["periodic_orbit_exists"] is False and doc["non_finite"]
    assert set(doc["non_finite"].values()) <= {"nan", "+inf", "-inf"}


@pytest.mark.slow  # compiles every kernel in the process (about 40 s here): the default suite stays under 5 minutes
def test_no_writable_numba_cache_falls_back_with_one_warning(tmp_path):
    """Where numba finds no writable cache folder (read-only install, unwritable HOME: simulated by making every
    numba cache locator fail), the ideal engine walks (compiled in the process, or on the Fortran path with one
    warning line), not a 'cannot cache function' traceback; the period agrees with the gait's to 1e-6 s."""
    pytest.importorskip("numba")
    p = py(
        """
        import sys
        import numba.core.caching as caching
        def refuse(self):
            raise PermissionError(13, "Permission denied", self.get_cache_path())
        caching._CacheLocator.ensure_cache_path = refuse
        from walker_mj.cli.main import main
        sys.exit(main(["simulate", "--steps", "1", "--no-plots", "--quiet", "--out", "run.json"]))
    """,
        tmp_path,
    )
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr
    lines = p.stderr.strip().splitlines()  # the generic engine compiles in the process: no line, or one warning
    assert len(lines) <= 1 and all(line.startswith("walker-mj: warning: numba cannot cache") for line in lines), lines
    run = json.loads((tmp_path / "run.json").read_text())
    period = walker_mj.load_gait("default").metrics["step_period"]
    assert abs(run["steps"][0]["period"] - period) < 1e-6, (run["steps"][0]["period"], period)


@pytest.mark.slow
def test_evaluate_of_constant_coefficient_gait_is_standard_json(tmp_path):
    """A gait whose outputs are constant (every row of alpha one value) is evaluated to standard JSON saying
    no periodic orbit exists, without a traceback."""

    def flat(d):
        n = len(d["alpha"][0])
        d["alpha"] = [[0.3] * n, [2.8] * n]

    p = cli(["evaluate", write_gait(tmp_path / "g.json", flat)], tmp_path)
    assert "Traceback" not in p.stderr and p.returncode == 3, p.stderr  # no periodic orbit: exit 3
    assert json.loads(p.stdout)["periodic_orbit_exists"] is False


def test_work_bound_admits_the_usual_walks_and_announces_long_ones():
    """MAX_STEPS steps at the shipped settings (and rk4 at 1 ms) pass the work check; a walk estimated over
    30 s is announced with its estimate; 1e-9 s is refused naming the 30 min bound."""
    from walker_mj.cli.mujoco_args import announce_work
    from walker_mj.sim.mujoco_settings import default_settings
    from walker_mj.sim.mujoco_sim import check_work

    st = default_settings()
    assert check_work(st, MAX_STEPS)["seconds"] < 1800
    assert check_work(st.replace(integrator="rk4", timestep=1e-3), MAX_STEPS)["seconds"] < 1800
    notes = []
    gait = walker_mj.load_gait("default")
    announce_work(st, 10, gait, notes.append)
    assert notes == []
    announce_work(st.replace(timestep=5e-6), 10, gait, notes.append)
    assert len(notes) == 1 and "expect about" in notes[0], notes
    with pytest.raises(ArgumentError, match="30 min"):
        announce_work(st.replace(timestep=1e-9), 1, gait, notes.append)
