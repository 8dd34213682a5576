"""Plugins the Python way: the example package's entry points reach the command line, a broken one is one line.

The plugin is made installed without touching the test environment: a folder on PYTHONPATH holding the
module and a ``*.dist-info`` (METADATA, entry_points.txt written from the package's own pyproject.toml),
which importlib.metadata discovers exactly as it discovers a ``pip install``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from walker_mj import engines, plugins

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = ROOT / "examples" / "walker_mj_plugin"
CLI = [sys.executable, "-m", "walker_mj.cli.main"]


def install(site: Path, name: str, groups: dict[str, dict[str, str]], modules: dict[str, str]) -> Path:
    """Make distribution ``name`` installed in ``site``: its modules (file name -> text) and entry points."""
    site.mkdir(parents=True, exist_ok=True)
    for file, text in modules.items():
        (site / file).write_text(text)
    info = site / f"{name}-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1.0\n")
    lines = [f"[{g}]\n" + "".join(f"{k} = {v}\n" for k, v in eps.items()) for g, eps in groups.items()]
    (info / "entry_points.txt").write_text("\n".join(lines))
    return site


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The example plugin package, installed from its pyproject.toml into a folder of its own."""
    meta = tomllib.loads((PLUGIN / "pyproject.toml").read_text())["project"]
    module = "walker_mj_example_plugin.py"
    return install(
        tmp_path_factory.mktemp("site"), meta["name"], meta["entry-points"], {module: (PLUGIN / module).read_text()}
    )


def test_the_docs_show_the_example_packages_entry_points():
    """docs/extending.md's pyproject block names exactly the example package's entry points."""
    text = (ROOT / "docs" / "extending.md").read_text()
    block = text.split("```toml\n", 1)[1].split("```", 1)[0]
    shown = tomllib.loads(block)["project"]["entry-points"]
    assert shown == tomllib.loads((PLUGIN / "pyproject.toml").read_text())["project"]["entry-points"]
    assert set(shown) == set(plugins.GROUPS)


def cli(args: list[str], site: Path, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), str(ROOT)]), MUJOCO_GL="egl")
    return subprocess.run(CLI + args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def test_the_plugin_engine_and_controller_walk_mujocos_records_bit_for_bit(site, tmp_path):
    """``--engine mujoco_python`` (the plugin: MuJoCo in the loop's Python ticks) under ``--controller critical``
    (the plugin: kd = 2 sqrt(kp)) walks the designed walk (status ok: the orbit check) and the built-in
    MuJoCo engine's records under the same controller exactly (the compiled ticks' contract,
    tests/test_mujoco_ticks.py)."""
    runs = {}
    for engine in ("mujoco_python", "mujoco"):
        out = tmp_path / f"{engine}.json"
        argv = [
            "simulate",
            "--engine",
            engine,
            "--controller",
            "critical",
            "--steps",
            "2",
            "--quiet",
            "--out",
            str(out),
        ]
        r = cli(argv, site, tmp_path)
        assert r.returncode == 0, r.stderr
        runs[engine] = json.loads(out.read_text())
    assert runs["mujoco_python"]["engine"] == "mujoco_python" and runs["mujoco_python"]["status"] == "ok"
    assert runs["mujoco_python"]["info"]["controller"] == "critical"
    assert runs["mujoco_python"]["steps"] == runs["mujoco"]["steps"]


def test_the_plugin_sweep_kind_runs(site, tmp_path):
    """``walker-mj sweep leg_mass`` walks its cases (the plant's description's leg[0].mass scaled) and writes its files."""
    r = cli(["sweep", "leg_mass", "--n", "2", "--steps", "1", "--jobs", "1", "--out", "sw"], site, tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "sw" / "sweep_leg_mass.json").read_text())
    assert [run["inputs"]["plant"]["leg[0].mass"] for run in doc["runs"]] == pytest.approx([0.8, 1.2], abs=1e-12)
    assert all(run["status"] != "error" for run in doc["runs"]), doc["runs"]
    assert (tmp_path / "sw" / "sweep_leg_mass.png").stat().st_size > 0


def test_the_plugins_are_in_help_and_the_plugin_robot_loads_by_name(site, tmp_path):
    """``simulate --help`` offers the plugin engine, controller and robot; ``load_robot`` builds the robot:
    RABBIT with its torso at 10 kg, every other value the shipped one's (total mass 30 kg against 32 kg)."""
    help_text = cli(["simulate", "--help"], site, tmp_path).stdout
    assert all(name in help_text for name in ("mujoco_python", "critical", "rabbit_light")), help_text
    code = (
        "import walker_mj; r = walker_mj.load_robot('rabbit_light'); s = walker_mj.load_robot('rabbit')\n"
        "assert r.name == 'rabbit_light' and r.leg == s.leg and r.joints == s.joints, r\n"
        "assert (r.torso.mass, r.mass, s.mass) == (10.0, 30.0, 32.0), (r.torso.mass, r.mass, s.mass)"
    )
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), str(ROOT)]))
    subprocess.run([sys.executable, "-c", code], check=True, env=env, cwd=tmp_path, timeout=120)


def test_a_broken_plugin_is_one_warning_line_and_the_others_run(site, tmp_path):
    """An engine whose import raises and a sweep kind that is no SweepKind are each named in one warning
    line; simulate still runs, the working plugin still appears, a built-in name cannot be taken."""
    broken = tmp_path / "broken_site"
    shutil.copytree(site, broken)
    install(
        broken,
        "broken_plugin",
        {
            "walker_mj.engines": {"crash": "broken_plugin:ENGINE", "mujoco": "broken_plugin:ENGINE"},
            "walker_mj.sweeps": {"wrong": "not_a_kind:NOT_A_KIND"},
        },
        {"broken_plugin.py": "raise RuntimeError('this plugin is broken')\n", "not_a_kind.py": "NOT_A_KIND = 3\n"},
    )
    r = cli(["simulate", "--steps", "1", "--quiet"], broken, tmp_path)
    assert r.returncode == 0, r.stderr
    warn = [line for line in r.stderr.splitlines() if line.startswith("walker-mj: warning: plugin")]
    assert len(warn) == 3 and not [line for line in r.stderr.splitlines() if line not in warn], r.stderr
    assert "engine 'crash'" in warn[0] and "RuntimeError: this plugin is broken" in warn[0]
    assert "engine 'mujoco'" in warn[1] and "built-in" in warn[1]
    assert "sweep kind 'wrong'" in warn[2] and "expected a robust.sweeps.SweepKind, got 3" in warn[2]
    r = cli(["sweep", "wrong"], broken, tmp_path)
    assert r.returncode == 2 and "sweep kind 'wrong'" in r.stderr and "invalid choice: 'wrong'" in r.stderr
    assert "'leg_mass'" in r.stderr.splitlines()[-1]  # the working plugin's kind is still offered
    assert len(r.stderr.splitlines()) == 4, r.stderr  # crash, mujoco, wrong: one line each, then the usage error


def test_plugins_are_read_lazily_and_once(monkeypatch):
    """Importing walker_mj reads no entry point; the registries read each group once, however often asked."""
    calls = []
    real = plugins.metadata.entry_points
    monkeypatch.setattr(plugins.metadata, "entry_points", lambda **kw: calls.append(kw) or real(**kw))
    plugins.load.cache_clear()
    try:
        engines.names(), engines.get("ideal"), engines.names()
        assert calls == [{"group": "walker_mj.engines"}]
    finally:
        plugins.load.cache_clear()
    code = (
        "import importlib.metadata as m; seen = []; real = m.entry_points\n"
        "m.entry_points = lambda **kw: seen.append(kw) or real(**kw)\n"
        "import walker_mj, walker_mj.api, walker_mj.cli.main; assert not seen, seen"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120, cwd=ROOT)


def test_the_example_package_installed_by_pip_reaches_the_command_line(tmp_path):
    """The example package built and installed by pip itself (``pip install --target``: its own pyproject, its
    wheel's dist-info written by setuptools) gives the command line its engine, controller and sweep kind: the
    plugin engine walks the designed walk (status ok, the orbit check) under the plugin controller, and
    ``sweep --help`` offers the plugin's kind."""
    target = tmp_path / "installed"
    pip = [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(target), str(PLUGIN)]
    subprocess.run(pip, check=True, capture_output=True, text=True, timeout=300)
    assert list(target.glob("walker_mj_example_plugin-*.dist-info/entry_points.txt"))
    out = tmp_path / "run.json"
    argv = ["simulate", "--engine", "mujoco_python", "--controller", "critical", "--steps", "2", "--quiet"]
    r = cli(argv + ["--out", str(out)], target, tmp_path)
    assert r.returncode == 0, r.stderr
    run = json.loads(out.read_text())
    assert (run["engine"], run["status"], run["info"]["controller"]) == ("mujoco_python", "ok", "critical")
    assert "leg_mass" in cli(["sweep", "--help"], target, tmp_path).stdout
