"""Atomic output: an interrupted write never truncates or loses a result file."""

import json
import subprocess
import sys
import textwrap

import pytest

from walker_mj.util.atomic import OutputExistsError, atomic_path, atomic_write_json, atomic_write_text


def test_exception_mid_write_keeps_old_file(tmp_path):
    """An exception while writing leaves the previous file intact and no temporary file behind."""
    target = tmp_path / "metrics.json"
    atomic_write_json(target, {"a": 1})
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text('{"a": 2, "trunc')
            raise RuntimeError("interrupted")
    assert json.loads(target.read_text()) == {"a": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]


def test_killed_process_leaves_no_truncated_file(tmp_path):
    """A process killed in the middle of a write leaves either no file or the old complete one."""
    target = tmp_path / "out.json"
    atomic_write_json(target, {"complete": True})
    script = textwrap.dedent(f"""
        import os, signal
        from walker_mj.util.atomic import atomic_path
        with atomic_path({str(target)!r}) as tmp:
            with open(tmp, "w") as fh:
                fh.write('{{"complete": fal')
                fh.flush()
                os.kill(os.getpid(), signal.SIGKILL)
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True)
    assert proc.returncode != 0
    assert json.loads(target.read_text()) == {"complete": True}


def test_refuses_to_overwrite_without_force(tmp_path):
    """An existing output is not overwritten when force is False."""
    target = tmp_path / "r.md"
    atomic_write_text(target, "first")
    with pytest.raises(OutputExistsError, match="--force"):
        atomic_write_text(target, "second", force=False)
    assert target.read_text() == "first"
    atomic_write_text(target, "second", force=True)
    assert target.read_text() == "second"
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())  # no temporary left


def test_output_gets_umask_permissions(tmp_path):
    """Atomically written files get the usual 0666-less-umask permissions, not mkstemp's 0600."""
    import os
    import stat

    umask = os.umask(0o022)
    try:
        path = atomic_write_text(tmp_path / "x.json", "{}")
    finally:
        os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
