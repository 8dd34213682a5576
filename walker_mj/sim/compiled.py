"""numba's loader for the compiled modules (:mod:`walker_mj.sim.mujoco_kernel`, :mod:`walker_mj.sim.compliant_kernel`):
each imported with numba's cache in a folder named by a hash of the sources it compiles, so an edit of a shared source
never leaves a stale kernel.  numba is the optional extra ``walker_mj[fast]``; without it (or without a writable cache
folder) :func:`load` says why and the callers run their numpy paths.
"""

from __future__ import annotations

import hashlib
import importlib
import os
import sys
import warnings
from pathlib import Path

KERNEL_SOURCES = ("sim/mujoco_kernel.py", "control/flat_law.py", "sim/compliant_law.py", "control/correction.py")
"""The files whose functions the kernels compile (relative to the package; the MuJoCo ticks compile the robots'
law and layout loops of ``control/flat_law.py`` into ``sim/mujoco_kernel.py``, and ``sim/compliant_kernel.py``
compiles the contact law's impedance and reference gains of ``sim/compliant_law.py``)."""


def cache_dir(root: Path | None = None) -> Path:
    """numba's cache folder for the kernel, named by a hash of every file in :data:`KERNEL_SOURCES` (numba checks
    only the file of each cached function: an edit of a shared source alone would leave a stale kernel), under
    ``NUMBA_CACHE_DIR`` when that is set, else the package's ``sim/__pycache__``."""
    root = Path(__file__).resolve().parents[1] if root is None else Path(root)
    digest = hashlib.sha256()
    for rel in KERNEL_SOURCES:
        digest.update((root / rel).read_bytes())
    base = Path(os.environ["NUMBA_CACHE_DIR"]) if os.environ.get("NUMBA_CACHE_DIR") else root / "sim" / "__pycache__"
    return base / f"walker_mj-kernel-{digest.hexdigest()[:16]}"


def load(name: str):
    """(module, '') for the compiled module ``walker_mj.sim.NAME`` (one of :data:`KERNEL_SOURCES`), imported
    with numba's cache in :func:`cache_dir`; (None, why) where numba is missing or cannot cache here."""
    try:  # numba is optional (walker_mj[fast])
        import numba  # numba's import takes about a second: only when the compiled path runs
    except ImportError as exc:
        return None, f"numba is not installed ({exc}); install walker_mj[fast]"
    before = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(cache_dir())  # read when the module's functions are decorated
    try:
        module = importlib.import_module(f"walker_mj.sim.{name}")
    except RuntimeError as exc:  # numba found no writable cache folder (read-only install, unwritable HOME)
        if "cannot cache" not in str(exc):
            raise
        sys.modules.pop(f"walker_mj.sim.{name}", None)
        why = f"numba cannot cache the compiled kernel here ({exc})"
        warnings.warn(
            f"{why}: the numpy path runs instead (the same figures to rounding, slower); set NUMBA_CACHE_DIR to a "
            f"writable folder to compile it",
            RuntimeWarning,
            stacklevel=3,
        )
        return None, why
    finally:
        numba.config.CACHE_DIR = before
    return module, ""
