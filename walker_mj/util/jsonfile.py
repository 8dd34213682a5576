"""Reading JSON input files with one clear error line."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from walker_mj.exceptions import WalkerError


def read_json(path: str | Path, what: str, error: type[WalkerError] = WalkerError) -> Any:
    """Parse the JSON file at ``path``.

    Args:
        path: The file.
        what: How the message names it (e.g. "gait file").
        error: The exception class to raise.

    Raises:
        error: "<what> '<path>' does not exist" or "... is not valid JSON: ...".
    """
    path = Path(path)
    if not path.is_file():
        raise error(f"{what} '{path}' does not exist")
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise error(f"{what} '{path}' is not valid JSON: {exc}") from None
