"""Compile a chain of plain-float functions with numba, each bound to the compiled copies of the ones before it.

The hot laws (:mod:`walker_mj.control.hzd_fast`, :mod:`walker_mj.control.clf_qp`) are written once, as plain
Python functions on floats, tuples and arrays that call one another by name.  Interpreted, they are the Python
paths; :func:`compile_chain` gives the compiled paths from the same source.  numba is the optional extra
``walker_mj[fast]``: without it (or with ``WALKER_MJ_NO_JIT`` set, unless ``force``) the functions come back as
they are.
"""

from __future__ import annotations

import os
import types


def compile_chain(functions, force: bool = False, **options) -> dict:
    """{name: function} of ``functions`` (in dependency order), compiled with numba ``njit(**options)`` where it
    is installed, each bound by name into the globals of those after it; the plain functions otherwise."""
    if os.environ.get("WALKER_MJ_NO_JIT") and not force:
        return {fn.__name__: fn for fn in functions}
    try:
        from numba import njit  # numba is optional (walker_mj[fast]); its import takes about a second
    except ImportError:
        return {fn.__name__: fn for fn in functions}
    options = {"nogil": True, "error_model": "numpy", **options}
    env: dict = {}
    for fn in functions:
        bound = types.FunctionType(fn.__code__, {**fn.__globals__, **env}, fn.__name__, fn.__defaults__)
        bound.__qualname__ = fn.__qualname__
        env[fn.__name__] = njit(**options)(bound)
    return env
