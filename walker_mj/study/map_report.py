"""The settings map's report: ``report.md`` with its tables, figures and diagnosis, and ``settings_map.json``,
for any robot (the robot and its sha256 named in the report).

:func:`write_report` writes everything atomically into one folder; :func:`check_outputs`
refuses existing outputs (before any work starts) unless ``force``.
"""

from __future__ import annotations

import math
from pathlib import Path

from walker_mj.provenance import made_with
from walker_mj.sim.mujoco_settings import PRESETS
from walker_mj.study import grid
from walker_mj.study.diagnosis import diagnose
from walker_mj.study.settings_map import METRICS, point
from walker_mj.util.atomic import atomic_write_json, atomic_write_text, check_writable, staged_folder
from walker_mj.util.report import MISSING, gains_text, is_real, md_lines, pct

OUTPUTS = ("report.md", "settings_map.json")


def _wall_text(mp: dict) -> str:
    """The map's wall time: the whole command's, measured from the process start to the report's writing
    (figures drawn), where it was recorded, with the points' share; maps made before that record only the
    points'."""
    if mp.get("command_wall_time") is not None:
        return (
            f"wall time {mp['command_wall_time']:.0f} s for the whole command, from the interpreter's start to "
            f"this report's writing ({mp['wall_time']:.0f} s of it running the points)"
        )
    return f"wall time {mp['wall_time']:.0f} s running the points (the whole command's was not recorded)"


def _resumed_text(mp: dict) -> str:
    """The sentence saying that part of the map came from an interrupted run's journal (its wall time not above)."""
    k = int(mp.get("n_resumed") or 0)
    if not k:
        return ""
    return (
        f" {k} of the {mp.get('n_measured', mp['n_points'])} measured points were resumed from an interrupted "
        f"run's journal (`--resume`): the wall time above is this run's, for the other "
        f"{mp.get('n_measured', mp['n_points']) - k}; the CPU seconds are summed over every point, both runs."
    )


def check_outputs(folder: Path, force: bool, with_json: bool = True) -> None:
    """Raise if the report, its figures or (``with_json``) its JSON exist and ``force`` is off."""
    for name in OUTPUTS if with_json else OUTPUTS[:1]:
        check_writable(folder / name, force)
    figs = folder / "figures"
    if figs.is_dir() and any(figs.glob("*.png")):
        check_writable(next(figs.glob("*.png")), force)


MARKED = ("bouncing", "slipping", "saturated")
"""Statuses of a walk of every step that is not the designed one for a reason of its own: named in the cell."""


def _walk_note(w: dict) -> str:
    """A cell's mark: why the walk is not the designed one (nothing for ``ok``)."""
    if not w.get("walked"):
        return f"**{w.get('status', 'error')} ({w.get('steps', 0)} steps)**"
    irregular = f"irregular (spread {pct(w.get('period_spread'), 1)})"
    if w.get("status") in MARKED:
        return f"**{w['status']}**" + ("" if w.get("regular") else f" ({irregular})")
    if not w.get("regular"):
        return f"**{irregular}**"
    return "†" if w.get("status") == "other_orbit" else ""


def _point_cell(r: dict, digits: int = 2) -> str:
    """A map point's cell: its walk's period / dq1- and its isolated impact's dq+ errors as percentages, then the
    walk's mark (:func:`_walk_note`)."""
    errors = [pct(r.get(sec, {}).get(key), digits, sign=sec == "walk") for sec, key, _ in METRICS]
    note = _walk_note(r.get("walk", {}))
    return " / ".join(errors) + (f" {note}" if note else "")


def _defaults_table(mp: dict, cell) -> list[str]:
    """Markdown: ``cell(row, gait)`` per default-valued setting (a row of ``mp["expectations"]``) and gait."""
    rows = [["setting (matched otherwise)", *(grid.gait_label(mp, x) for x in mp["gaits"])]]
    return md_lines(rows + [[row["setting"], *(cell(row, x) for x in mp["gaits"])] for row in mp["expectations"]])


def expectations_table(mp: dict) -> list[str]:
    """Markdown: 'what to expect at MuJoCo's defaults' (period / dq1- / impact dq+ errors per gait)."""
    return _defaults_table(mp, lambda row, x: _point_cell(point(mp["results"], "default_alone", x, row["setting"]), 1))


def torque_table(mp: dict) -> list[str]:
    """Markdown: the largest commanded |u| over the last steps [N m] per default-valued setting and gait."""
    torque = lambda c: f"{c:.0f}" if is_real(c) else MISSING  # noqa: E731
    return _defaults_table(mp, lambda row, x: torque(row["gaits"][x]["peak_torque"]))


def axis_table(mp: dict, axis: dict) -> list[str]:
    """Markdown: per value, each gait's period / dq1- / dq+ errors and walk notes."""
    g = mp["gaits"]
    unit = f" [{axis['unit']}]" if axis["unit"] else ""
    rows = [[f"value{unit}", "tc used [ms]", *(grid.gait_label(mp, x) for x in g)]]
    for v in axis["values"]:
        rs = [point(mp["results"], axis["name"], x, v) for x in g]
        e = rs[0].get("effective", {})
        tc = f"{1e3 * e['timeconst_effective']:g}" + (" (clamped)" if e.get("clamped") else "") if e else "—"
        rows.append([f"{v * axis['scale']:g}", tc, *map(_point_cell, rs)])
    return md_lines(rows)


def slope_table(mp: dict, axis: dict) -> list[str]:
    """Markdown: fitted slopes (and fit ranges) per gait and error."""
    fits = mp["fits"].get(axis["name"], {})
    rows = [["gait", *(label for _, _, label in METRICS)]]
    for g in mp["gaits"]:
        cells = []
        for _, key, _ in METRICS:
            f = fits.get(g, {}).get(key, {})
            if f.get("x_range") and math.isfinite(f.get("slope", math.nan)):
                lo, hi = (x * axis["scale"] for x in f["x_range"])
                head = (
                    f"**{f['slope']:.2f}**"
                    if f["power_law"]
                    else f"{f['slope']:.2f} ({f['n']} points only)"
                    if f["n"] < 4
                    else f"no power law ({f['slope']:.2f})"
                )
                cells.append(f"{head}, R² {f['r2']:.2f} ({lo:g}–{hi:g} {axis['unit']}, {f['n']} pts)")
            else:
                cells.append("— (within 0.02 % of the floor)")
        rows.append([grid.gait_label(mp, g), *cells])
    return md_lines(rows)


def _preset_order(mp: dict) -> list[str]:
    return [p for p in PRESETS if p in mp["presets"]] + [p for p in mp["presets"] if p not in PRESETS]


def presets_table(mp: dict) -> list[str]:
    """Markdown: each preset's resolved settings and its errors per gait."""
    g = mp["gaits"]
    rows = [["preset", *(grid.gait_label(mp, x) for x in g)]]
    for name in _preset_order(mp):
        rows.append([f"`{name}`", *(_point_cell(point(mp["results"], "preset", x, name), 1) for x in g)])
    lines = md_lines(rows) + [""]
    for name in _preset_order(mp):
        text = ", ".join(f"{k} {v}" for k, v in mp["presets"][name].items()) or "the shipped MJCF, nothing overridden"
        lines.append(f"- `{name}`: {text}")
    return lines


def _robot_text(mp: dict) -> str:
    """The robot the map walked, in words (maps written before the robot was recorded: the three-link walker)."""
    ident = mp.get("identity")
    if not ident:
        return ""
    return f"Robot `{ident['robot']}` (sha256 {ident['robot_sha256'][:12]}), through the generic stack. "


def render_markdown(mp: dict, figures: list[Path], folder: Path) -> str:
    """The report's markdown text."""
    rel = lambda p: Path(p).relative_to(folder).as_posix()  # noqa: E731
    by_name = {p.stem: p for p in figures}
    out = _intro(mp)
    out += expectations_table(mp)
    out += [
        "",
        "Largest commanded hip torque |u| over the last steps [N m] (the shipped gaits were designed for "
        "|u| <= 40 N m in the ideal model; no torque limit is applied here):",
        "",
    ] + torque_table(mp)
    out += ["", "## Presets", ""] + presets_table(mp)
    out += _clamp_section(mp) + _axis_sections(mp, by_name, rel)
    if "friction" in by_name:
        out += ["", "## Friction and cone, both cones", "", f"![friction]({rel(by_name['friction'])})"]
    if mp.get("provenance"):  # maps written before the stamp existed have none
        out += ["", "---", made_with(mp["provenance"])]
    return "\n".join(out) + "\n"


def _intro(mp: dict) -> list[str]:
    """The report's title, what a point measures, the run, the statuses' words and the defaults' heading."""
    n, tail = mp["n_steps"], mp["tail"]
    return [
        "# MuJoCo settings map: where MuJoCo agrees with the ideal hybrid model",
        "",
        f"{_robot_text(mp)}Each point walks a gait {n} steps in MuJoCo from its post-impact state (the HZD controller "
        f"on the analytic model, {gains_text(mp.get('gains'))}, 1 kHz control where the timestep divides 1 ms) and "
        f"measures, against the designed orbit: the mean period and pre-impact stance rate dq1- of the last {tail} "
        f"steps, and the impact's post-impact rates dq+ from the designed pre-impact state against the model's "
        f"impact map (an isolated impact, `compare.robot_impact.isolated_impact`). Errors are MuJoCo minus ideal over |ideal|; dq+ is the norm of "
        f"the rate error over the norm of the ideal dq+. One setting varies at a time; the others stay at the "
        f"shipped `matched` settings ({mp.get('matched', 'see the presets')}).",
        "",
        f"Run: {mp['n_points']} points ({mp.get('n_measured', mp['n_points'])} distinct settings measured) on "
        f"{mp['jobs']} worker processes: {_wall_text(mp)}, {mp['cpu_seconds']:.0f} CPU seconds "
        f"summed over the points"
        + (
            f" (the machine's load average was {mp['load_average'][0]:.1f} at the start "
            f"and {mp['load_average'][1]:.1f} at the end: the wall time includes other "
            f"users' work)"
            if mp.get("load_average")
            else ""
        )
        + f", MuJoCo {mp['platform']['mujoco']}, "
        f"{mp.get('cpu', 'CPU not recorded')}{', commit ' + mp['commit'] if mp.get('commit') else ''}."
        + _resumed_text(mp)
        + (" **Quick mode (few points): not the full map.**" if mp["quick"] else ""),
        "",
        "A walk marked **irregular** walked every step but not on one repeating orbit (per-step period spread "
        "(max - min) / mean > 0.5 % over the last steps): its mean errors describe another, wandering gait. "
        "† marks a regular walk whose status is `other_orbit`: it repeats, but its period or dq1- is beyond the "
        "designed orbit's 1 % / 2 % (every engine's rule, `walk.outcome.classify_orbit`). **bouncing** and "
        "**slipping** mark a walk whose stance foot was off the floor more than 1 ms, or slid more than 0.5 mm, "
        "per step over the steady steps (`walk.outcome.conclude`); **saturated** one whose motors were clipped.",
        "",
        "## What to expect at MuJoCo's defaults",
        "",
        "Each MuJoCo default alone (values read from MuJoCo), then all of them; cells are period / dq1- / "
        "impact dq+ errors.",
        "",
    ]


def _clamp_section(mp: dict) -> list[str]:
    """The points where MuJoCo's time-constant clamp changed the contact asked for (none: no section)."""
    if not mp["clamped"]:
        return []
    return [
        "",
        "## MuJoCo's time-constant clamp",
        "",
        "MuJoCo raises solref's time constant to 2 timesteps (the `refsafe` flag) without a warning; "
        "at these points the contact the user asked for is not the one simulated:",
        "",
    ] + [
        f"- timestep {1e3 * c['timestep']:g} ms: requested {1e3 * c['timeconst_requested']:g} ms, "
        f"effective {1e3 * c['timeconst_effective']:g} ms ({c['axis']})"
        for c in mp["clamped"]
    ]


def _axis_sections(mp: dict, by_name: dict, rel) -> list[str]:
    """One section per axis: its figure, fitted slopes (log axes), errors table, diagnosis figure and text."""
    out: list[str] = []
    diag = diagnose(mp)
    for axis in mp["axes"]:
        out += ["", f"## {axis['title'][0].upper() + axis['title'][1:]}", "", f"Held: {axis['held']}.", ""]
        if axis["name"] in by_name:
            out += [f"![{axis['title']}]({rel(by_name[axis['name']])})", ""]
        if axis["log"]:
            out += [
                "Fitted slopes p of log |e - e0| against log value (e0: the error at the most ideal value, "
                "the floor the other settings leave; regular walks only):",
                "",
                *slope_table(mp, axis),
                "",
            ]
        out += ["Period / dq1- / impact dq+ errors:", ""] + axis_table(mp, axis) + [""]
        if axis["name"] + "_diagnosis" in by_name:
            out += [f"![diagnosis]({rel(by_name[axis['name'] + '_diagnosis'])})", ""]
        out += ["**Diagnosis.** " + diag.get(axis["name"], "")]
    return out


def write_report(mp: dict, folder: str | Path, force: bool = False, write_json: bool = True, clock=None) -> Path:
    """Write the figures, ``settings_map.json`` (unless ``write_json`` is off) and ``report.md`` into
    ``folder``; returns report.md's path.  Existing outputs are refused unless ``force``.

    ``clock()`` (the command's wall time so far, :func:`walker_mj.util.machine.command_wall_time`) is
    read once the figures are drawn, into ``mp["command_wall_time"]``: the JSON and the report then
    hold the whole command's wall time but for their own writing (milliseconds)."""
    from walker_mj.study.map_figures import write_figures  # imports matplotlib (heavy): loaded to draw

    folder = Path(folder)
    check_outputs(folder, force, with_json=write_json)
    with staged_folder(folder) as stage:  # the report is published whole, or not at all
        figs = write_figures(mp, stage / "figures")
        if clock is not None:
            mp["command_wall_time"] = clock()
        if write_json:
            atomic_write_json(stage / "settings_map.json", mp, force=True)
        atomic_write_text(stage / "report.md", render_markdown(mp, figs, stage), force=True)
    return folder / "report.md"
