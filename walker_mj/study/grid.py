"""The axes of the settings map: which MuJoCo setting is varied, over what values, with what held.

Every axis varies one setting from a preset (default ``matched``, the shipped MJCF) and holds every other setting at
the preset's value; ``held`` says what that is in words, for the figure titles.  Values are in SI units; ``scale``
and ``unit`` give the display.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from walker_mj.sim.mujoco_settings import mujoco_defaults, preset


GAIT_LABELS = {
    "default": "default 0.6 m/s",
    "speed_0.40.json": "0.4 m/s",
    "speed_0.80.json": "0.8 m/s",
    "speed_1.00.json": "1.0 m/s",
}
"""The seed's walker's map gaits in words (a map records its own: ``labels``, :func:`gait_label`)."""


def gait_label(mp: dict, gait: str) -> str:
    """Gait ``gait`` of map ``mp`` in words (its recorded ``labels``; maps written before them: :data:`GAIT_LABELS`)."""
    return (mp.get("labels") or GAIT_LABELS).get(gait, gait)


def matched_text() -> str:
    """The shipped (``matched``) settings in words, read from the MJCF."""
    return preset("matched").text()


HIGH_DAMPRATIO = 6.0
"""The 'high' damping ratio of the time-constant axis (the matched contact's)."""

TYPICAL_FOOT = 0.02
"""A foot sphere of the size published MJCF walkers use [m] (Menagerie Go2: 22 mm); MuJoCo
itself has no default foot, so the ``mujoco-default`` preset keeps the MJCF's 1 mm."""

TC4 = 0.004
"""Time constant of the discretisation series [s]: 2 x the largest timestep (2 ms), so no point of it is clamped."""


@dataclasses.dataclass(frozen=True)
class Axis:
    """One factor of the map.

    Attributes:
        name: Key in the results.
        title: Figure/section title.
        unit: Display unit of the values; ``scale`` multiplies SI values into it.
        held: The settings held, in words.
        values: The setting's values (SI).
        points: One point (see :mod:`walker_mj.study.backend`) per value.
        log: Convergence axis (log-log plot with fitted slopes) or not.
    """

    name: str
    title: str
    unit: str
    scale: float
    held: str
    values: tuple
    points: tuple
    log: bool = True


FINE = 12
"""The fine map's points per coarse point on every axis (``axes(fine=True)``), over the same ranges."""


def _finer(values: tuple, log: bool) -> tuple:
    """``FINE`` times as many values from the first to the last of ``values`` (log- or evenly spaced, 4 digits)."""
    lo, hi, n = values[0], values[-1], FINE * len(values)
    grid = np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)
    return tuple(dict.fromkeys(float(f"{v:.4g}") for v in grid))


def _tc_axis(dampratio: float, values, matched: str) -> Axis:
    # keep tc >= 2 timesteps: lower the timestep instead of letting MuJoCo clamp
    pts = [{"solref": [tc, dampratio]} | ({"timestep": tc / 2} if tc < 2 * 2e-4 else {}) for tc in values]
    name, title = f"timeconst_dr{dampratio:g}", f"solref time constant at dampratio {dampratio:g}"
    held = f"matched otherwise ({matched}); timestep tc/2 where tc < 0.4 ms"
    return Axis(name, title, "ms", 1e3, held, tuple(values), tuple(pts))


def levels(quick: bool = False, fine: bool = False) -> dict[str, tuple]:
    """The values of each axis: solref time constants ``tc``, timesteps ``dt`` (``dt_tc4`` at the 4 ms contact), foot
    radii ``rho`` [s, s, m] and friction coefficients ``mu`` (``quick``: a few; ``fine``: :data:`FINE` times as many
    over the same ranges)."""
    if quick and fine:
        raise ValueError("quick and fine: choose one")
    if quick:
        return {"tc": (5e-4, 2e-3, 5e-3), "dt": (2e-4, 1e-3), "rho": (1e-4, 3e-3, 1e-2), "mu": (0.6, 2.0)}
    out = {
        "tc": (2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2),
        "dt": (5e-5, 1e-4, 2e-4, 2.5e-4, 5e-4, 1e-3, 2e-3),
        "dt_tc4": (1e-4, 2e-4, 5e-4, 1e-3, 2e-3),
        "rho": (1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 2e-2, 3e-2),
        "mu": (0.4, 0.6, 0.8, 1.0, 2.0),
    }
    return {k: _finer(v, k != "mu") for k, v in out.items()} if fine else out


def axes(quick: bool = False, fine: bool = False) -> list[Axis]:
    """The map's axes (``quick``: three points on each convergence axis, for tests and a first look;
    ``fine``: :data:`FINE` times as many points over the same ranges; :func:`levels`)."""
    lv, matched = levels(quick, fine), matched_text()
    held = f"matched otherwise ({matched})"
    dts, rhos, mus = lv["dt"], lv["rho"], lv["mu"]
    out = [_tc_axis(HIGH_DAMPRATIO, lv["tc"], matched)] + ([] if quick else [_tc_axis(1.0, lv["tc"], matched)])
    title = "timestep (the matched contact; MuJoCo clamps tc to 2 timesteps)"
    out.append(Axis("timestep", title, "ms", 1e3, held, dts, tuple({"timestep": dt} for dt in dts)))
    if not quick:
        points = tuple({"timestep": dt, "solref": [TC4, HIGH_DAMPRATIO]} for dt in lv["dt_tc4"])
        title = "timestep at a 4 ms contact (never clamped)"
        out.append(Axis("timestep_tc4", title, "ms", 1e3, "solref 4 ms/6, matched otherwise", lv["dt_tc4"], points))
    out.append(Axis("foot_radius", "foot radius", "mm", 1e3, held, rhos, tuple({"foot_radius": r} for r in rhos)))
    for cone in ("pyramidal", "elliptic"):
        points = tuple({"friction": mu, "cone": cone} for mu in mus)
        out.append(Axis(f"friction_{cone}", f"friction, {cone} cone", "", 1.0, held, mus, points, log=False))
    return out


def default_alone(quick: bool = False) -> list[tuple[str, dict]]:
    """MuJoCo's default value of each setting alone (matched otherwise), then all of them: the
    rows of the table 'what to expect at MuJoCo's defaults'.  Values are read from MuJoCo
    (:func:`walker_mj.sim.mujoco_settings.mujoco_defaults`)."""
    md = mujoco_defaults()
    sr, si = list(md["solref"]), list(md["solimp"])
    rows = [
        ("matched (shipped)", {}),
        (f"solref {sr[0] * 1e3:g} ms/{sr[1]:g} alone", {"solref": sr}),
        ("solref and solimp at default", {"solref": sr, "solimp": si}),
        (f"timestep {md['timestep'] * 1e3:g} ms alone", {"timestep": md["timestep"]}),
        (f"foot radius {TYPICAL_FOOT * 1e3:g} mm alone", {"foot_radius": TYPICAL_FOOT}),
        (f"friction {md['friction']:g}, {md['cone']} cone", {"friction": md["friction"], "cone": md["cone"]}),
        (f"friction {md['friction']:g}, elliptic cone", {"friction": md["friction"], "cone": "elliptic"}),
        (
            f"integrator {md['integrator']}, noslip {md['noslip_iterations']}",
            {"integrator": md["integrator"], "noslip_iterations": md["noslip_iterations"]},
        ),
        ("every MuJoCo default (1 mm foot)", {"preset": "mujoco-default"}),
        (
            f"every MuJoCo default and a {TYPICAL_FOOT * 1e3:g} mm foot",
            {"preset": "mujoco-default", "foot_radius": TYPICAL_FOOT},
        ),
    ]
    return rows[:2] + rows[-2:-1] if quick else rows
