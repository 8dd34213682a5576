"""The MuJoCo settings flags shared by ``simulate``, ``compare``, ``render`` and ``sweep``.

Order of precedence: the MJCF's own values, then ``--contact PRESET``, then ``--settings
FILE`` (a JSON object of :class:`~walker_mj.sim.mujoco_settings.MujocoSettings` fields,
optionally with ``"preset"``), then the single-value flags.  A bad value is one error line
(``walker-mj: error: ...``) and exit code 2.
"""

from __future__ import annotations

import argparse

from walker_mj.cli.common import nonneg_int, parse_float, pos_float
from walker_mj.sim.mujoco_settings import PRESETS, SETTING_FIELDS, resolve
from walker_mj.exceptions import WalkerError
from walker_mj.util.jsonfile import is_finite_number
from walker_mj.util.limits import duration_text, mujoco_work


def _floats(n: int):
    def parse(text: str) -> tuple:
        parts = text.replace(",", " ").split()
        if len(parts) != n:
            raise argparse.ArgumentTypeError(f"expected {n} numbers separated by spaces or commas, got {text!r}")
        vals = tuple(parse_float(p) for p in parts)
        if not all(v == v and abs(v) != float("inf") for v in vals):
            raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
        return vals

    return parse


_TYPES = {"positive": pos_float, "count": nonneg_int, "choice": None, "floats2": _floats(2), "floats5": _floats(5)}
"""argparse type of each field kind of :data:`~walker_mj.sim.mujoco_settings.SETTING_FIELDS`."""

FLAGS = tuple(
    (f.name, f.metadata["flag"], _TYPES[f.metadata["kind"]], f.metadata["help"], f.metadata["choices"])
    for f in SETTING_FIELDS
    if f.metadata["flag"]
)
"""(settings field, flag, argparse type, help, choices) of each single-value flag, from the settings' one field
list (the torque limit's flag is the common ``--torque-limit``)."""


def add_settings_args(parser: argparse.ArgumentParser) -> None:
    """Add ``--contact``, ``--settings`` and one flag per MuJoCo setting (default: the MJCF's values)."""
    g = parser.add_argument_group("MuJoCo settings (default: the MJCF's own values)")
    g.add_argument("--contact", choices=PRESETS, metavar="PRESET", help=f"named preset: {', '.join(PRESETS)}")
    g.add_argument(
        "--settings",
        dest="settings_file",
        metavar="FILE",
        help='JSON file of MuJoCo settings (any subset of the fields; optional "preset")',
    )
    for field, flag, typ, text, choices in FLAGS:
        kw = {"type": typ} if typ is not None else {}
        if choices:
            kw["choices"] = choices
        else:
            kw["metavar"] = flag.lstrip("-").upper().replace("-", "_")
        g.add_argument(flag, dest=f"mj_{field}", help=text, **kw)


def settings_from_args(args: argparse.Namespace):
    """The :class:`~walker_mj.sim.mujoco_settings.MujocoSettings` the flags ask for (SimulationError, one line: an
    unreadable settings file or an invalid combination)."""
    changes = {f: getattr(args, f"mj_{f}") for f, *_ in FLAGS if getattr(args, f"mj_{f}", None) is not None}
    # the one --torque-limit (cli.common) saturates the controller in every engine and is MuJoCo's motor limit too
    return resolve(
        getattr(args, "contact", None),
        file=getattr(args, "settings_file", None),
        torque_limit=getattr(args, "torque_limit", None),
        **changes,
    )


def refuse_unused_settings(args: argparse.Namespace, run: str) -> None:
    """Refuse (WalkerError, one line naming the flags as spelt, before any work) MuJoCo settings flags on a run that
    uses no MuJoCo setting (``run`` names it, e.g. "the ideal engine")."""
    named = [("--contact", "contact"), ("--settings", "settings_file")] + [(flag, f"mj_{f}") for f, flag, *_ in FLAGS]
    flags = [flag for flag, dest in named if getattr(args, dest, None) is not None]
    if flags:
        raise WalkerError(
            f"{', '.join(flags)}: MuJoCo settings, but {run} uses none of them "
            f"(drop {'it' if len(flags) == 1 else 'them'}, or run the MuJoCo engine)"
        )


LONG_WALK_SECONDS = 30.0
"""A MuJoCo walk estimated to take longer than this [s] is announced with its estimate."""


def announce_work(settings, n_steps: int, gait, note) -> None:
    """Refuse (ArgumentError, one line, before any work) a MuJoCo walk whose worst case is over
    :data:`walker_mj.util.limits.MAX_MUJOCO_SECONDS`; ``note`` (a callable) says how long one will take when the
    estimate is over :data:`LONG_WALK_SECONDS`."""
    from walker_mj.sim.mujoco_sim import MujocoOptions, check_work

    opt = MujocoOptions()
    worst = check_work(settings, n_steps, opt)
    period = gait.metrics.get("step_period") if isinstance(gait.metrics, dict) else None
    period = float(period) if is_finite_number(period) and 0 < period < opt.t_max_step else opt.t_max_step
    work = mujoco_work(n_steps, period, settings.timestep, settings.integrator)
    if work["seconds"] > LONG_WALK_SECONDS:
        note(
            f"this walk takes about {work['physics_steps']:.3g} MuJoCo physics steps: expect about "
            f"{duration_text(work['seconds'])} (at most {duration_text(worst['seconds'])}; estimated from "
            f"walker_mj.util.limits' per-step cost)"
        )
