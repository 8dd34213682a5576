"""Write the three-engine report (ideal, MuJoCo, Drake) for the default, 0.4 and 1.0 m/s gaits.

Usage (from the repository root; about 10 minutes on 2 cores)::

    python scripts/engines_report.py [--out reports/engines] [--steps 30] [--force]
    python scripts/engines_report.py --from-metrics   # figures and report.md again from metrics.json

Needs the ``[drake]`` extra.  Writes ``report.md``, ``metrics.json`` and ``figures/``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

GAITS = ("default", "speed_0.40", "speed_1.00")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="reports/engines")
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--force", action="store_true", help="overwrite an existing report")
    ap.add_argument(
        "--from-metrics",
        action="store_true",
        help="redraw the figures and rewrite report.md from the folder's metrics.json (no simulation)",
    )
    args = ap.parse_args(argv)
    if args.from_metrics:
        import json

        from walker_mj.compare.engines_report import discussion, write_figures, write_markdown

        m = json.loads((Path(args.out) / "metrics.json").read_text())
        write_figures(m, Path(args.out))
        write_markdown(m, Path(args.out), discussion(m))
        return 0
    from walker_mj.compare.engines_report import build_engines_report
    from walker_mj.gait.gaitfile import Gait, default_gait
    from walker_mj.gait.library import gait_dir
    from walker_mj.util.atomic import check_writable

    out = Path(args.out)
    for name in ("report.md", "metrics.json"):
        check_writable(out / name, args.force)
    gaits = []
    for name in GAITS:
        gaits.append(default_gait() if name == "default" else Gait.load(gait_dir() / f"{name}.json"))
    build_engines_report(
        gaits,
        out,
        n_steps=args.steps,
        command=f"python scripts/engines_report.py --steps {args.steps}",
        progress=lambda s: print(s, file=sys.stderr, flush=True),
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
