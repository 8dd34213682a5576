"""WalkerParams: validation and JSON round trip."""

import json
import math

import pytest

from walker_mj.exceptions import ParamsError
from walker_mj.params import WalkerParams


def test_defaults_are_the_classic_values():
    """Defaults are the Grizzle/Westervelt three-link values named in the design."""
    p = WalkerParams()
    assert (p.r, p.l, p.m, p.m_hip, p.m_torso, p.g) == (1.0, 0.5, 5.0, 15.0, 10.0, 9.81)
    assert p.m_total == pytest.approx(35.0)


def test_json_round_trip(tmp_path):
    """Saving and loading JSON returns equal parameters."""
    p = WalkerParams(r=0.9, l=0.4, m=4.0, m_hip=12.0, m_torso=8.0, g=9.8)
    path = tmp_path / "p.json"
    path.write_text(json.dumps(p.to_dict()))
    assert WalkerParams.from_json(path) == p
    assert set(json.loads(path.read_text())) == {"r", "l", "m", "m_hip", "m_torso", "g"}


@pytest.mark.parametrize("field,value", [("r", 0.0), ("l", -1.0), ("m", math.inf), ("g", math.nan), ("m_hip", "x")])
def test_invalid_values_name_the_field(field, value):
    """Non-positive, non-finite or non-numeric values raise a ValueError naming the field."""
    with pytest.raises(ValueError, match=field):
        WalkerParams(**{field: value})


def test_unknown_and_missing_keys(tmp_path):
    """Unknown and missing keys in JSON raise ParamsError naming the key."""
    d = WalkerParams().to_dict()
    with pytest.raises(ParamsError, match="mass"):
        WalkerParams.from_dict({**d, "mass": 1.0})
    del d["m_torso"]
    with pytest.raises(ParamsError, match="m_torso"):
        WalkerParams.from_dict(d)
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ParamsError, match="JSON"):
        WalkerParams.from_json(bad)
    with pytest.raises(ParamsError, match="does not exist"):
        WalkerParams.from_json(tmp_path / "missing.json")
