"""scripts/compliant_settings_map.py: the settings map's compliant column (its first point, the stiffest contact of
the time-constant axis at dampratio 6), the theory against MuJoCo's committed figure."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from walker_mj.sim import compliant_plant

ROOT = Path(__file__).resolve().parents[1]

NO_KERNEL = compliant_plant.kernel() is None
pytestmark = [pytest.mark.slow] if NO_KERNEL else []
"""Without numba the theory walks on its numpy path (about 0.5 s per step): these walks are then slow checks."""


def _script():
    spec = importlib.util.spec_from_file_location(
        "compliant_settings_map", ROOT / "scripts" / "compliant_settings_map.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_first_map_point_is_predicted_and_the_output_is_not_overwritten(tmp_path, capsys):
    mod = _script()
    out = tmp_path / "col.json"
    assert mod.main(["--limit", "1", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    row = doc["rows"][0]
    assert row["compliant_discrete"]["status"] == row["mujoco"]["status"] == "ok"
    # the discretised theory predicts MuJoCo's period error there within 0.1 points (the validate claim's target)
    assert abs(row["unexplained_period"]) < 1e-3
    assert doc["provenance"]["mujoco"] and doc["map_commit"]
    assert mod.main(["--limit", "1", "--out", str(out)]) == 2  # exists: refused without --force
    assert "exists" in capsys.readouterr().err


def test_gait_names_and_settings_of_map_points():
    mod = _script()
    assert mod.gait_name("speed_0.40.json") == "speed-0.40" and mod.gait_name("default") == "default"
    st = mod.settings_of({"solref": [0.004, 6.0], "timestep": 0.0001})
    assert st.timestep == 0.0001 and tuple(st.solref) == (0.004, 6.0) and st.noslip_iterations == 5  # matched's
    assert mod.settings_of({"preset": "mujoco-default"}).noslip_iterations == 0
