"""Hostile cases (issue 11): bad files and paths, faults, signals and concurrency against the command line
and the API.  Every case runs in a subprocess with its own time limit, so a hang fails that case, not the
suite."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
LIMIT = 60
"""Per-case time limit [s] (a healthy case takes 1-5 s on 2 shared cores)."""


def cli(args, cwd, timeout=LIMIT, env=None, **kw) -> subprocess.CompletedProcess:
    """Run ``walker-mj args`` as a process; fails the test (TimeoutExpired) if it hangs."""
    return subprocess.run(
        [sys.executable, "-m", "walker_mj.cli.main", *map(str, args)],
        cwd=cwd,
        env=env or ENV,
        capture_output=True,
        text=True,
        timeout=timeout,
        **kw,
    )


def py(code: str, cwd, timeout=LIMIT, env=None) -> subprocess.CompletedProcess:
    """Run a Python snippet as a process with a time limit."""
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        cwd=cwd,
        env=env or ENV,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def one_error_line(p: subprocess.CompletedProcess, *words: str, code: int = 2) -> str:
    """Assert exit ``code``, no traceback and exactly one stderr line 'walker-mj: error: ...' naming ``words``."""
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert "Traceback" not in p.stderr, p.stderr
    assert p.returncode == code, (p.returncode, p.stderr)
    assert len(lines) == 1 and lines[0].startswith("walker-mj: error: "), lines
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def no_work(p: subprocess.CompletedProcess) -> None:
    """The command failed before simulating anything (no progress or status lines)."""
    assert "simulating" not in p.stderr and "steps" not in p.stdout


def gait_dict() -> dict:
    from walker_mj.gait.gaitfile import default_gait

    return default_gait().to_dict()


def write_gait(path: Path, edit) -> Path:
    d = gait_dict()
    edit(d)
    path.write_text(json.dumps(d))
    return path


# ---------------------------------------------------------------------- output paths, before any work
def test_output_that_is_a_folder_refused_even_with_force(tmp_path):
    """An output path that is a folder: one line naming it, exit 2, even with --force, before any work."""
    (tmp_path / "d").mkdir()
    p = cli(["simulate", "--steps", 1, "--json", "d", "--force", "--no-plots"], tmp_path)
    one_error_line(p, "'d'", "folder")
    no_work(p)
    assert sorted(x.name for x in tmp_path.iterdir()) == ["d"] and not any((tmp_path / "d").iterdir())


@pytest.mark.parametrize("kind", ["symlink", "fifo"])
def test_output_that_is_a_link_or_device_refused_even_with_force(kind, tmp_path):
    """An output path that is a symbolic link or a FIFO is never renamed over, even with --force."""
    (tmp_path / "target.json").write_text("target")
    if kind == "symlink":
        (tmp_path / "o").symlink_to("target.json")
    else:
        os.mkfifo(tmp_path / "o")
    p = cli(["simulate", "--steps", 1, "--json", "o", "--force", "--no-plots"], tmp_path)
    one_error_line(p, "'o'", "symbolic link" if kind == "symlink" else "not a regular file")
    no_work(p)
    assert (tmp_path / "o").is_symlink() == (kind == "symlink") and (tmp_path / "target.json").read_text() == "target"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["o", "target.json"]


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--steps", 1, "--json", "f/run.json"],
        ["simulate", "--steps", 1, "--plots", "f"],
        ["demo", "--out", "f", "--steps", 1],
        ["optimize", "--out", "f/g.json", "--quiet"],
        ["render", "--out", "f/w.mp4", "--steps", 1],
        ["sweep", "slope", "--out", "f", "--n", 2, "--jobs", 1],
    ],
    ids=["simulate-json", "simulate-plots", "demo-out", "optimize-out", "render-out", "sweep-out"],
)
def test_output_under_a_file_refused_before_work(argv, tmp_path):
    """An output whose parent is a file (incl. --plots FILE, demo --out FILE): one line naming it, exit 2."""
    (tmp_path / "f").write_text("a file")
    p = cli(argv, tmp_path)
    one_error_line(p, "f")
    no_work(p)
    assert (tmp_path / "f").read_text() == "a file"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["f"]


def _as_other_user(args: list[str], cwd: Path, preload: tuple[str, ...] = ()) -> subprocess.CompletedProcess:
    """Run the CLI as user 'nobody' (from root: import as root, then drop privileges) or as this user.

    Neither the interpreter (under /root) nor the checkout (a clean clone under a 0700 folder, as CI
    makes) need be readable by 'nobody': every module of the package (the commands import theirs
    lazily) and ``preload`` are imported before the privileges are dropped.
    """
    if os.geteuid() != 0:
        return cli(args, cwd)
    modules = ", ".join(
        ("locale", "walker_mj.cli.main", "walker_mj.util.jsonfile", "walker_mj.util.progress") + preload
    )
    code = f"""
        import importlib, os, pkgutil, sys
        import walker_mj
        for info in pkgutil.walk_packages(walker_mj.__path__, "walker_mj.", onerror=lambda name: None):
            try:  # optional extras (drake, gymnasium) may be absent: their modules are then not needed
                importlib.import_module(info.name)
            except Exception:
                pass
        import {modules}
        walker_mj.cli.main.build_parser()
        os.setgid(65534); os.setuid(65534)
        sys.exit(walker_mj.cli.main.main({[str(a) for a in args]!r}))
    """
    return py(code, cwd)


@pytest.fixture
def shared_dir():
    """A folder other users can enter (pytest's tmp_path is private to root)."""
    d = Path(tempfile.mkdtemp(prefix="walker_hostile_", dir="/tmp"))
    d.chmod(0o755)
    yield d
    subprocess.run(["chmod", "-R", "u+rwx", str(d)], check=False)
    shutil.rmtree(d, ignore_errors=True)


def _permissions_bite(path: Path, mode: int) -> bool:
    """True when the current (or dropped-to) user is really refused by ``mode`` on ``path``."""
    return os.geteuid() == 0 or not os.access(path, mode)


def test_read_only_output_folder_refused_before_work(shared_dir):
    """A read-only output folder (non-root user): one line naming the folder, exit 2, before any work."""
    ro = shared_dir / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    if not _permissions_bite(ro, os.W_OK):
        pytest.skip("permissions do not apply to this user")
    p = _as_other_user(["simulate", "--steps", 1, "--json", ro / "run.json"], shared_dir)
    one_error_line(p, "not writable")
    no_work(p)
    assert not any(ro.iterdir())


@pytest.mark.parametrize("kind", ["gait", "params"])
def test_unreadable_input_is_one_line(kind, shared_dir):
    """An input file this (non-root) user cannot read: one line naming it, exit 2."""
    src = shared_dir / f"{kind}.json"
    src.write_text(json.dumps(gait_dict() if kind == "gait" else gait_dict()["params"]))
    src.chmod(0o600 if os.geteuid() == 0 else 0o000)
    if not _permissions_bite(src, os.R_OK):
        pytest.skip("permissions do not apply to this user")
    argv = (
        ["simulate", "--steps", 1, "--gait", src, "--no-plots"]
        if kind == "gait"
        else ["optimize", "--params", src, "--quiet"]
    )
    p = _as_other_user(argv, shared_dir, () if kind == "gait" else ("walker_mj.gait.planar_optimize",))
    one_error_line(p, src.name, "cannot be read")


# ---------------------------------------------------------------------- no overwrite without --force
def test_file_appearing_during_the_run_is_not_overwritten(tmp_path):
    """A file created at the output path while the run works is kept; the run ends with one line, exit 2."""
    out = tmp_path / "run.json"
    proc = subprocess.Popen(
        [sys.executable, "-m", "walker_mj.cli.main", "simulate", "--steps", "2", "--json", str(out), "--no-plots"],
        cwd=tmp_path,
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # the start-up check has passed once the run announces itself
        first = proc.stderr.readline()
        assert "simulating" in first, first
        out.write_text("precious")
        stdout, rest = proc.communicate(timeout=LIMIT)
    finally:
        proc.kill()
    assert proc.returncode == 2 and "Traceback" not in rest, rest
    errors = [ln for ln in rest.splitlines() if ln.startswith("walker-mj:")]  # the rest is the progress bar
    assert len(errors) == 1 and "appeared" in errors[0] and "--force" in errors[0], errors
    assert out.read_text() == "precious"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["run.json"]  # no temporary left


@pytest.mark.parametrize(
    "argv,existing",
    [
        (["compare", "--out", "rep", "--steps", 12], "rep/periods.png"),
        (["demo", "--out", "rep", "--steps", 1], "rep/compare/runs.json"),
    ],
    ids=["compare", "demo"],
)
def test_every_report_file_is_checked_before_work(argv, existing, tmp_path):
    """Any file the report would write (not only report.md) is refused up front without --force."""
    target = tmp_path / existing
    target.parent.mkdir(parents=True)
    target.write_text("precious")
    p = cli(argv, tmp_path)
    one_error_line(p, target.name, "--force")
    assert target.read_text() == "precious"
    assert [x for x in tmp_path.rglob("*") if x.is_file()] == [target]


def test_concurrent_writers_without_force_one_wins(tmp_path):
    """Two writers that both passed the start-up check: the first publishes, the second is refused."""
    p = py(
        f"""
        from walker_mj.util.atomic import OutputExistsError, atomic_write_text, check_writable
        path = {str(tmp_path / "r.md")!r}
        check_writable(path, force=False)      # writer A's start-up check
        # writer B (another process) passes its own check and publishes first
        import subprocess, sys
        subprocess.run([sys.executable, "-c", "from walker_mj.util.atomic import atomic_write_text as w; "
                        "w(%r, 'B', force=False)" % path], check=True)
        try:
            atomic_write_text(path, "A", force=True)   # the command line passes force=True after its check
        except OutputExistsError as exc:
            print("refused:", exc)
    """,
        tmp_path,
    )
    assert p.returncode == 0, p.stderr
    assert "refused:" in p.stdout and "appeared" in p.stdout
    assert (tmp_path / "r.md").read_text() == "B"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["r.md"]


def test_exclusive_publish_without_hard_links(tmp_path):
    """On a file system without hard links (os.link fails with EPERM) the exclusive publish still
    creates a new file and refuses one that appeared, leaving no temporary."""
    p = py(
        f"""
        import errno, os
        from walker_mj.util.atomic import OutputExistsError, atomic_path, atomic_write_text
        def no_link(*a, **k):
            raise OSError(errno.EPERM, "Operation not permitted")
        os.link = no_link
        d = {str(tmp_path)!r}
        atomic_write_text(d + "/new.txt", "new", force=False)
        try:
            with atomic_path(d + "/old.txt", force=False) as tmp:
                tmp.write_text("replaced")
                open(d + "/old.txt", "w").write("old")  # appears after the check, before the publish
        except OutputExistsError:
            print("refused")
    """,
        tmp_path,
    )
    assert p.returncode == 0 and p.stdout.strip() == "refused", p.stderr
    assert (tmp_path / "new.txt").read_text() == "new" and (tmp_path / "old.txt").read_text() == "old"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["new.txt", "old.txt"]


# ---------------------------------------------------------------------- SIGTERM in the write window
_TERM_IN = {
    # (module, class or None, function): SIGTERM to this process right after that call, mid-write
    "json": ("os", None, "fsync"),
    "png": ("matplotlib.figure", "Figure", "savefig"),
}


@pytest.mark.parametrize("what", ["json", "png"])
def test_sigterm_in_write_window_leaves_no_temporary(what, tmp_path):
    """SIGTERM while a .json or .png output is written: no temporary left, no output, exit 143, one line."""
    mod, cls, name = _TERM_IN[what]
    code = f"""
        import importlib, os, signal, sys, time
        owner = importlib.import_module({mod!r})
        owner = getattr(owner, {cls!r}) if {cls!r} else owner
        orig = getattr(owner, {name!r})
        def hit(*a, **k):
            r = orig(*a, **k)
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(10)
            return r
        setattr(owner, {name!r}, hit)
        from walker_mj.cli.main import main
        args = ["simulate", "--steps", "1"]
        args += ["--json", "out/run.json", "--no-plots"] if {what!r} == "json" else ["--plots", "out"]
        sys.exit(main(args))
    """
    p = py(code, tmp_path)
    assert p.returncode == 143, p.stderr
    assert "Traceback" not in p.stderr and "terminated by SIGTERM" in p.stderr
    out = tmp_path / "out"
    left = sorted(x.name for x in out.iterdir()) if out.exists() else []
    assert not [n for n in left if n.startswith(".")], left
    assert left == [], left


@pytest.mark.slow  # the default suite stays under 5 minutes; run with -m slow
def test_sigterm_while_encoding_video_leaves_no_temporary(tmp_path):
    """SIGTERM while the .mp4 is encoded: no .walk.mp4.*.mp4 temporary, no video, exit 143."""
    pytest.importorskip("mediapy")
    code = """
        import os, signal, sys, time
        import mediapy
        orig = mediapy.VideoWriter.add_image
        def hit(self, image):
            orig(self, image)
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(10)
        mediapy.VideoWriter.add_image = hit
        from walker_mj.cli.main import main
        sys.exit(main(["render", "--engine", "ideal", "--steps", "1", "--width", "64", "--height", "48",
                       "--out", "v/walk.mp4"]))
    """
    (tmp_path / "v").mkdir()  # an output folder must exist (render refuses to create one)
    p = py(code, tmp_path)
    if p.returncode == 2 and "backend" in p.stderr.lower():
        pytest.skip(f"no off-screen OpenGL here: {p.stderr.strip()}")
    assert p.returncode == 143, p.stderr
    left = sorted(x.name for x in (tmp_path / "v").iterdir()) if (tmp_path / "v").exists() else []
    assert left == [], left


# ---------------------------------------------------------------------- sweep workers die with their parent
def _children_gone(pids: list[int], timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        alive = [
            p
            for p in pids
            if Path(f"/proc/{p}").exists()
            and "zombie" not in Path(f"/proc/{p}/status").read_text(errors="replace").lower()
        ]
        if not alive:
            return True
        time.sleep(0.1)
    return False


@pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs /proc")
@pytest.mark.parametrize("sig", ["SIGTERM", "SIGKILL"])
def test_sweep_workers_exit_when_parent_dies(sig, tmp_path):
    """A sweep's parent killed (SIGTERM or SIGKILL) while its workers run: every worker exits within 5 s."""
    code = f"""
        import os, time
        from walker_mj.runner.tasks import run_tasks
        def task(i):
            open({str(tmp_path)!r} + f"/w{{os.getpid()}}", "w").close()
            time.sleep(60)
        run_tasks(task, [{{"i": i}} for i in range(4)], jobs=2, progress=False)
    """
    proc = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(code)],
        env=ENV,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + LIMIT
        while len(list(tmp_path.glob("w*"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        pids = [int(p.name[1:]) for p in tmp_path.glob("w*")]
        assert len(pids) == 2, "workers did not start"
        proc.send_signal(getattr(signal, sig))
        proc.wait(timeout=LIMIT)
        assert _children_gone(pids, 5.0), f"workers {pids} outlived their parent"
    finally:  # whatever happened, leave no process behind
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def _children_of(pid: int) -> list[int]:
    """Process ids whose parent is ``pid`` (from /proc/*/stat)."""
    kids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            kids.append(int(stat.parent.name))
    return kids


@pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs /proc")
def test_sigterm_to_sweep_command_stops_workers(tmp_path):
    """walker-mj sweep with 2 jobs, SIGTERM to the parent: exit 143, its workers gone, no output or temporary."""
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "walker_mj.cli.main",
            "sweep",
            "torque_limit",
            "--n",
            "4",
            "--steps",
            "200",
            "--jobs",
            "2",
            "--quiet",
            "--out",
            str(tmp_path / "out"),
        ],
        env=ENV,
        cwd=tmp_path,
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + LIMIT
        while len(kids := _children_of(proc.pid)) < 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert len(kids) >= 2, "the sweep's workers did not start"
        time.sleep(0.5)  # let the workers start their runs
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=LIMIT)
        assert proc.returncode == 143 and "Traceback" not in err, err
        assert _children_gone(kids, 5.0), f"workers {kids} outlived the sweep"
        out = tmp_path / "out"
        assert not out.exists() or not any(out.iterdir())
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


# ---------------------------------------------------------------------- standard JSON, stdout
def _strict_json(text: str):
    def bad(constant):
        raise AssertionError(f"non-standard JSON constant {constant}")

    return json.loads(text, parse_constant=bad)


def test_evaluate_of_infeasible_gait_prints_standard_json(tmp_path):
    """evaluate of a gait without a periodic orbit prints standard JSON (any non-finite figure: null plus the reason
    in non_finite) and says it has no orbit."""

    def lean(d):
        d["alpha"][0] = [a - 1.0 for a in d["alpha"][0]]

    path = write_gait(tmp_path / "g.json", lean)
    p = cli(["evaluate", path], tmp_path)
    assert p.returncode == 3, p.stderr  # no periodic orbit: the verdict's exit 3 (docs/cli.md)
    assert p.stderr.splitlines()[-1].startswith("walker-mj: verdict: ")
    doc = _strict_json(p.stdout)
    assert doc["periodic_orbit_exists"] is False
    for pointer, why in doc.get("non_finite", {}).items():
        node = doc
        for part in pointer.strip("/").split("/"):
            node = node[int(part)] if isinstance(node, list) else node[part]
        assert node is None and why in ("nan", "+inf", "-inf")


def test_json_files_are_standard(tmp_path):
    """Every JSON file the package writes is standard: non-finite numbers become null with the reason."""
    p = py(
        f"""
        import numpy as np
        from walker_mj.util.atomic import atomic_write_json
        atomic_write_json({str(tmp_path / "x.json")!r}, {{"a": float("nan"), "b": [1.0, np.float32("-inf")],
                                                          "c": {{"d/e": np.inf}}, "n": np.int64(3)}})
    """,
        tmp_path,
    )
    assert p.returncode == 0, p.stderr
    doc = _strict_json((tmp_path / "x.json").read_text())
    assert doc["a"] is None and doc["b"] == [1.0, None] and doc["c"]["d/e"] is None and doc["n"] == 3
    assert doc["non_finite"] == {"/a": "nan", "/b/1": "-inf", "/c/d~1e": "+inf"}


def test_closed_stdout_is_a_quiet_exit(tmp_path):
    """stdout closed by the reader (evaluate | head -1): no traceback, nothing on stderr, exit 141."""
    r, w = os.pipe()
    os.close(r)
    try:
        p = subprocess.run(
            [sys.executable, "-m", "walker_mj.cli.main", "evaluate", "default"],
            cwd=tmp_path,
            env=ENV,
            stdout=w,
            stderr=subprocess.PIPE,
            text=True,
            timeout=LIMIT,
        )
    finally:
        os.close(w)
    assert p.returncode == 141, p.stderr
    assert p.stderr.strip() == ""


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
def test_full_stdout_is_one_line(tmp_path):
    """stdout on a full device (> /dev/full): one error line naming standard output, exit 2."""
    with open("/dev/full", "w") as full:
        p = subprocess.run(
            [sys.executable, "-m", "walker_mj.cli.main", "evaluate", "default"],
            cwd=tmp_path,
            env=ENV,
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            timeout=LIMIT,
        )
    one_error_line(p, "standard output")


# ---------------------------------------------------------------------- hostile input files
HOSTILE_JSON = {
    "int400": lambda d: d.__setitem__("r", int("9" * 400)),
    "int5000": '{"r": ' + "1" * 5000 + "}",
    "nested": "[" * 100_000 + "]" * 100_000,
}


@pytest.mark.parametrize("case", list(HOSTILE_JSON))
def test_hostile_params_file_is_one_line(case, tmp_path):
    """A params file with a 400- or 5000-digit integer or 100 000 nested brackets: one line, exit 2."""
    spec = HOSTILE_JSON[case]
    path = tmp_path / "p.json"
    if callable(spec):
        params = gait_dict()["params"]
        spec(params)
        path.write_text(json.dumps(params))
    else:
        path.write_text(spec)
    p = cli(["optimize", "--params", path, "--quiet", "--out", "g.json"], tmp_path)
    one_error_line(p, "p.json")
    assert not (tmp_path / "g.json").exists()


@pytest.mark.parametrize("case", ["nested", "int5000"])
def test_hostile_gait_file_is_one_line(case, tmp_path):
    """A gait file with 100 000 nested brackets or a 5000-digit integer: one line naming it, exit 2."""
    path = tmp_path / "g.json"
    path.write_text(HOSTILE_JSON[case])
    one_error_line(cli(["simulate", "--gait", path, "--no-plots"], tmp_path), "g.json")


@pytest.mark.parametrize("degree", [13, 60, 1100])
def test_evaluate_and_simulate_agree_on_max_degree(degree, tmp_path):
    """A gait above the maximum Bezier degree (12) is refused by evaluate and simulate with the same line."""

    def high(d):
        d["degree"] = degree
        d["alpha"] = [[0.1] * (degree + 1), [0.2] * (degree + 1)]

    path = write_gait(tmp_path / "g.json", high)
    lines = [
        one_error_line(cli(argv, tmp_path), "degree", "12")
        for argv in (["evaluate", path], ["simulate", "--gait", path, "--no-plots"])
    ]
    assert lines[0] == lines[1]


@pytest.mark.parametrize("bad", ["strings", "booleans", "fixed_point_strings"])
def test_gait_numbers_must_be_numbers(bad, tmp_path):
    """Gait alpha (or fixed point) given as strings or booleans is refused with one line naming the field."""

    def edit(d):
        if bad == "strings":
            d["alpha"][0] = [str(a) for a in d["alpha"][0]]
        elif bad == "booleans":
            d["alpha"][1][2] = True
        else:
            d["fixed_point"]["q_minus"] = [str(v) for v in d["fixed_point"]["q_minus"]]

    path = write_gait(tmp_path / "g.json", edit)
    field = "fixed_point.q_minus" if bad == "fixed_point_strings" else "alpha"
    for argv in (["evaluate", path], ["simulate", "--gait", path, "--no-plots"]):
        one_error_line(cli(argv, tmp_path), field)


# ---------------------------------------------------------------------- API
def test_params_accept_numpy_scalars_and_refuse_non_numbers(tmp_path):
    """WalkerParams takes numpy.float32/int64 (as the equal floats) and refuses bools, strings, huge ints."""
    p = py(
        """
        import numpy as np
        from walker_mj.exceptions import ParamsError
        from walker_mj.params import WalkerParams
        w = WalkerParams(r=np.float32(1.5), m=np.int64(4), g=np.float64(9.81))
        assert (w.r, w.m, w.g) == (1.5, 4.0, 9.81) and all(type(v) is float for v in w.to_dict().values())
        for bad in (True, np.bool_(True), "1.0", 10 ** 400, float("nan"), -1.0):
            try:
                WalkerParams(r=bad)
            except ParamsError as exc:
                assert "'r'" in str(exc)
            else:
                raise AssertionError(f"accepted r={bad!r}")
        print("ok")
    """,
        tmp_path,
    )
    assert p.returncode == 0 and p.stdout.strip() == "ok", p.stderr


def test_accel_refuses_wrong_length_torque(tmp_path):
    """PlanarModel.accel (the seed's walker's model) refuses a length-1 u instead of broadcasting it to both motors."""
    p = py(
        """
        import numpy as np
        from walker_mj.model.planar import PlanarModel
        from walker_mj.robot import three_link_description
        m = PlanarModel(three_link_description())
        q, dq = np.array([0.2, -0.4, 0.1]), np.zeros(3)
        for u in (np.array([1.0]), np.ones(3), np.ones((4, 1))):
            try:
                m.accel(q, dq, u)
            except ValueError as exc:
                assert "u" in str(exc)
            else:
                raise AssertionError(f"accepted u of shape {u.shape}")
        a = m.accel(q, dq, np.array([1.0, 2.0]))
        assert np.allclose(m.accel(np.tile(q, (4, 1)), np.zeros((4, 3)), np.tile([1.0, 2.0], (4, 1))), a)
        print("ok")
    """,
        tmp_path,
    )
    assert p.returncode == 0 and p.stdout.strip() == "ok", p.stderr


# ---------------------------------------------------------------------- MuJoCo and the viewer
def test_view_with_bad_display_is_one_line(tmp_path):
    """view with a display that cannot be opened: one line naming it (not GLFW's own warning), exit 2."""
    p = cli(["view", "--steps", 1], tmp_path, env={**ENV, "DISPLAY": ":987"})
    line = one_error_line(p, ":987")
    assert "GLFWError" not in p.stderr and "warnings.warn" not in p.stderr, line


def test_unstable_mujoco_run_leaves_no_log_file(tmp_path):
    """An unstable MuJoCo run writes no MUJOCO_LOG.TXT into the working folder and nothing on stdout."""
    p = py(
        """
        from walker_mj import engines
        from walker_mj.gait.gaitfile import default_gait
        from walker_mj.gait.robot_gait import as_robot_gait
        g = as_robot_gait(default_gait())
        q0, dq0 = g.post_impact_state()
        r = engines.get("mujoco").run(g, 2, gains=g.default_gains, start=(q0, dq0 * 1e3))
        assert r.status != "ok"
    """,
        tmp_path,
    )
    assert p.returncode == 0, p.stderr
    assert "MuJoCo warning" in p.stderr  # the warning is reported, on stderr
    assert p.stdout == ""
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


# ---------------------------------------------------------------------- owned by other branches
def _absurd_gait(tmp_path: Path) -> Path:
    return write_gait(tmp_path / "absurd.json", lambda d: d["fixed_point"].__setitem__("q_minus", [3.0, -6.0, 10.0]))


def test_absurd_gait_file_ends_non_ok_in_one_line(tmp_path):
    """A gait file whose fixed point is absurd ends the ideal walk non-ok: exit 1, no traceback, its status in
    the JSON (the process's time limit is a hang guard, not a measurement)."""
    gait = _absurd_gait(tmp_path)
    p = cli(["simulate", "--gait", gait, "--steps", "1", "--json", "run.json", "--no-plots"], tmp_path)
    assert "Traceback" not in p.stderr and p.returncode == 1, p.stderr
    assert json.loads((tmp_path / "run.json").read_text())["status"] in ("diverged", "no_impact", "lost_contact")


def test_ideal_engine_acts_on_negative_normal_force(tmp_path):
    """A post-impact rate x10 (negative stance normal force) is not 'ok' in the ideal engine."""
    p = py(
        """
        from walker_mj import engines
        from walker_mj.gait.gaitfile import default_gait
        from walker_mj.gait.robot_gait import as_robot_gait
        g = as_robot_gait(default_gait())
        q0, dq0 = g.post_impact_state()
        print(engines.get("ideal").run(g, 1, gains=g.default_gains, start=(q0, 10 * dq0)).status)
    """,
        tmp_path,
        timeout=30,
    )
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() not in ("ok", ""), p.stdout


def test_impact_transient_of_absurd_fixed_point_is_not_a_runtime_error(tmp_path):
    """The impact transient of a fixed point scaled by 1e6 or 0 ends with a WalkerError or a result."""
    p = py(
        """
        from walker_mj.compare.robot_impact import transient
        from walker_mj.exceptions import WalkerError
        from walker_mj.gait.gaitfile import default_gait
        from walker_mj.gait.robot_gait import as_robot_gait
        g = as_robot_gait(default_gait())
        for k in (1e6, 0.0):
            try:
                transient(g, None, g.q_minus * k, g.dq_minus * k)
            except WalkerError:
                pass
        print("ok")
    """,
        tmp_path,
        timeout=30,
    )
    assert p.returncode == 0 and p.stdout.strip() == "ok", p.stderr[-500:]


def test_controller_validates_gains_and_state(tmp_path):
    """The HZD law refuses kp=nan and torque_limit=-5; a NaN state gives no NaN torque silently."""
    p = py(
        """
        import numpy as np
        from walker_mj.control.planar import PlanarHZDController
        from walker_mj.exceptions import WalkerError
        from walker_mj.gait.gaitfile import default_gait
        from walker_mj.gait.robot_gait import as_robot_gait
        hzd = as_robot_gait(default_gait()).hzd
        for kw in ({"kp": float("nan")}, {"kd": float("inf")}, {"torque_limit": -5.0}):
            try:
                PlanarHZDController(hzd, **kw)
            except (ValueError, WalkerError):
                continue
            raise AssertionError(f"accepted {kw}")
        try:
            u = PlanarHZDController(hzd).torque(np.full(3, np.nan), np.zeros(3))
        except (ValueError, WalkerError, FloatingPointError):
            u = (0.0, 0.0)
        assert np.all(np.isfinite(u)), u
        print("ok")
    """,
        tmp_path,
        timeout=30,
    )
    assert p.returncode == 0 and p.stdout.strip() == "ok", p.stderr[-500:]
