"""The package ships what it needs: the packages list, package data and the MJCF lookup."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from walker_mj.exceptions import SimulationError
from walker_mj.robot import mjcf

ROOT = Path(__file__).resolve().parents[1]


def _config() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def _source(package: str, cfg: dict) -> Path:
    mapped = cfg.get("package-dir", {})
    return ROOT / mapped[package] if package in mapped else ROOT.joinpath(*package.split("."))


def test_every_source_package_is_listed():
    """Every folder with an __init__.py under walker_mj/ is in pyproject's explicit packages list."""
    cfg = _config()
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "walker_mj").rglob("__init__.py")}
    missing = found - set(cfg["packages"])
    assert not missing, f"packages missing from pyproject.toml [tool.setuptools] packages: {sorted(missing)}"
    for pkg in cfg["packages"]:
        assert _source(pkg, cfg).is_dir(), f"listed package {pkg} has no folder"


def test_package_data_globs_match_real_files():
    """Each package-data pattern names at least one existing file (no entries for files that do not exist)."""
    cfg = _config()
    for pkg, patterns in cfg["package-data"].items():
        for pattern in patterns:
            assert list(_source(pkg, cfg).glob(pattern)), f"package-data {pkg}: {pattern} matches no file"


def test_models_and_gaits_are_shipped():
    """The MJCF files and every shipped gait file are covered by package data."""
    cfg = _config()
    assert cfg["package-dir"]["walker_mj.models"] == "models"
    shipped = {
        p.resolve() for pkg, pats in cfg["package-data"].items() for pat in pats for p in _source(pkg, cfg).glob(pat)
    }
    needed = [
        ROOT / "models" / mjcf.ROBOT_XML,
        ROOT / "models" / mjcf.SCENE_XML,
        *(ROOT / "walker_mj" / "data" / "gaits").rglob("*.json"),
    ]
    assert all(p.resolve() in shipped for p in needed)


def test_models_dir_env_override(tmp_path, monkeypatch):
    """WALKER_MJ_MODELS wins; a folder without the MJCF is one clear SimulationError naming the file."""
    for name in (mjcf.ROBOT_XML, mjcf.SCENE_XML):
        (tmp_path / name).write_text((ROOT / "models" / name).read_text())
    monkeypatch.setenv("WALKER_MJ_MODELS", str(tmp_path))
    assert mjcf.models_dir() == tmp_path
    (tmp_path / mjcf.SCENE_XML).unlink()
    with pytest.raises(SimulationError, match="scene.xml"):
        mjcf.models_dir()
