"""A display check for the interactive viewer, with GLFW's complaint turned into one line."""

from __future__ import annotations

import os
import re
import sys
import warnings

from walker_mj.exceptions import WalkerError


def require_display() -> None:
    """Make sure GLFW can open the display the viewer will use.

    Raises:
        WalkerError: no display is set, or GLFW cannot open it (the message names
            the display and GLFW's reason, instead of GLFW printing its own warning).
    """
    name = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    hint = "use 'walker-mj render' for off-screen video"
    if sys.platform.startswith("linux") and not name:
        raise WalkerError(f"view needs a display (DISPLAY is not set); {hint}")
    try:
        import glfw
    except Exception as exc:  # the library itself is missing or broken
        raise WalkerError(f"view cannot load GLFW ({exc}); {hint}") from None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ok = glfw.init()
    if not ok:
        reasons = [_reason(str(w.message)) for w in caught]
        raise WalkerError(
            f"view cannot open the display '{name}': {'; '.join(reasons) or 'GLFW failed to start'}; {hint}"
        )


def _reason(text: str) -> str:
    """GLFW's "(65550) b'X11: Failed to open display :99'" as "X11: Failed to open display :99"."""
    match = re.search(r"b['\"](.*)['\"]\s*$", text)
    return match.group(1) if match else text
