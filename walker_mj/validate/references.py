"""The committed suite outputs (``reports/versions/*.json``) and which one a claim is compared with.

Each file is the JSON ``walker-mj validate --full`` wrote under one set of engine versions (its
``provenance`` stamp says which).  A claim is compared with the committed output of the installed
versions of the engine it depends on (MuJoCo claims: the same MuJoCo; Drake claims: the same MuJoCo and
Drake, since Drake reads MuJoCo's MJCF export); where none was committed, with :data:`DOCS_VERSIONS`', the
output the README's and docs' figures come from, and the row says so.
"""

from __future__ import annotations

import os
from pathlib import Path

from walker_mj.exceptions import WalkerError
from walker_mj.util.jsonfile import read_json

DOCS_VERSIONS = {"mujoco": "4.0.1", "drake": "1.51.1"}
"""The engine versions the README's and docs' figures were made with (their committed suite output)."""


def versions_dir() -> Path:
    """The folder of committed suite outputs: ``WALKER_MJ_VERSIONS``, else the wheel's
    ``walker_mj/data/versions``, else the checkout's ``reports/versions``."""
    env = os.environ.get("WALKER_MJ_VERSIONS")
    package = Path(__file__).resolve().parents[1]
    for folder in [Path(env)] if env else [package / "data" / "versions", package.parent / "reports" / "versions"]:
        if folder.is_dir():
            return folder
    return Path(env) if env else package.parent / "reports" / "versions"


def file_name(st: dict) -> str:
    """``mujoco-4.0.1_drake-1.51.1.json`` for a stamp."""
    return f"mujoco-{st.get('mujoco')}_drake-{st.get('drake') or 'none'}.json"


def load_output(path: str | Path) -> dict:
    """One suite output; raises WalkerError unless it is one (``provenance`` and ``claims``)."""
    doc = read_json(path, what="suite output")
    if not (isinstance(doc, dict) and isinstance(doc.get("provenance"), dict) and isinstance(doc.get("claims"), list)):
        raise WalkerError(f"'{path}' is not a 'walker-mj validate' output (no provenance or claims)")
    return doc


def committed(folder: Path | None = None) -> list[tuple[str, dict]]:
    """(file name, output) of every committed suite output, sorted by name."""
    folder = versions_dir() if folder is None else folder
    return [(p.name, load_output(p)) for p in sorted(folder.glob("mujoco-*.json"))]


def _values(doc: dict) -> dict:
    return {r["name"]: r["measured"] for r in doc["claims"] if r.get("measured") is not None}


def _matches(st: dict, installed: dict, engine: str) -> bool:
    keys = {"mujoco": ("mujoco",), "drake": ("mujoco", "drake")}.get(engine, ())
    return all(st.get(k) == installed.get(k) for k in keys)


class References:
    """Committed values per claim, chosen by the installed versions (or one given output for all claims)."""

    def __init__(self, installed: dict, outputs: list[tuple[str, dict]] | None = None, only: str | None = None):
        self.installed, self.forced = installed, only is not None
        if only is not None:
            self.outputs = [(Path(only).name, load_output(only))]
        else:
            self.outputs = committed() if outputs is None else outputs

    def lookup(self, name: str, engine: str) -> tuple[float | None, str | None, bool]:
        """(committed value, the output's file name, whether its versions are the installed ones)."""
        is_docs = lambda doc: all(doc["provenance"].get(k) == v for k, v in DOCS_VERSIONS.items())  # noqa: E731
        ordered = sorted(self.outputs, key=lambda item: not is_docs(item[1]))  # the docs' output first
        if not self.forced:
            same = [o for o in ordered if _matches(o[1]["provenance"], self.installed, engine)]
            exact = [o for o in same if _matches(o[1]["provenance"], self.installed, "drake")]
            for fname, doc in exact + same:
                if name in _values(doc):
                    return _values(doc)[name], fname, True
        for fname, doc in ordered:
            if name in _values(doc):
                return _values(doc)[name], fname, _matches(doc["provenance"], self.installed, engine)
        return None, None, False

    def ensemble(self, name: str, fname: str | None) -> dict | None:
        """The ``ensemble`` (median, min, max, starts) of claim ``name`` in the committed output ``fname`` (None: that
        file holds one start, as every file from before the ensemble claims)."""
        for f, doc in self.outputs:
            if f == fname:
                row = next((r for r in doc["claims"] if r.get("name") == name), None)
                return row.get("ensemble") if isinstance(row, dict) else None
        return None
