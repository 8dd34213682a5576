"""Choice of the off-screen OpenGL backend for MuJoCo (EGL, then OSMesa).

MuJoCo's Python bindings pick their OpenGL platform once, when ``mujoco`` is first imported, from the
``MUJOCO_GL`` environment variable (and PyOpenGL fixes its own platform on first use), so a backend that fails
cannot be swapped for another one inside the same process.  :func:`ensure_backend` therefore tries each candidate
in a short child process first (a tiny real render) -- the user's ``MUJOCO_GL`` only, if set, else ``egl``
(headless; without a GPU Mesa's llvmpipe renders on the CPU), then ``osmesa`` -- and configures this process for
the first one that works.  When ``mujoco`` was imported before with no ``MUJOCO_GL`` (its GL context class the
windowed GLFW one), the chosen headless context class is installed in its place, which :class:`mujoco.Renderer`
picks up.  If nothing works a :class:`~walker_mj.exceptions.RenderError` names, in one line, the Debian packages
that provide the backends.
"""

from __future__ import annotations

import dataclasses
import importlib
import os
import subprocess
import sys
import platform

from walker_mj.exceptions import RenderError

CANDIDATES = ("egl", "osmesa")
"""Backends tried, in order, when the user did not set ``MUJOCO_GL``."""


INSTALL_HINT = (
    "off-screen rendering needs EGL (Debian packages: libegl1 libegl-mesa0 libgl1-mesa-dri) "
    "or OSMesa (Debian package: libosmesa6)"
)

# A real 8x8 render in a fresh interpreter: import, GL context, MjrContext, read-back.
_PROBE = r"""
import mujoco
m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=".1"/></worldbody></mujoco>')
d = mujoco.MjData(m)
mujoco.mj_forward(m, d)
r = mujoco.Renderer(m, 8, 8)
r.update_scene(d)
img = r.render()
assert img.shape == (8, 8, 3)
try:
    from OpenGL import GL
    name = GL.glGetString(GL.GL_RENDERER)
    name = name.decode() if name else "?"
except Exception:
    name = "?"
r.close()
print("WALKER_MJ_GL_OK", name)
"""


@dataclasses.dataclass(frozen=True)
class Backend:
    """The backend in use: its ``MUJOCO_GL`` ``name``, the OpenGL ``renderer`` string the probe reported (e.g.
    ``llvmpipe ...``) and whether the name was ``user_set`` (in the user's environment)."""

    name: str
    renderer: str
    user_set: bool


_CHOSEN: Backend | None = None

_SET_ASIDE: str | None = None
"""A ``MUJOCO_GL`` value MuJoCo's import refuses, set aside by :func:`set_aside_invalid_gl`."""


def valid_gl_values() -> tuple[str, ...]:
    """The ``MUJOCO_GL`` values ``import mujoco`` accepts on this system, as its
    ``rendering/classic/gl_context.py`` checks them (any other value makes the import raise)."""
    extra = {"Linux": ("glx", "egl", "osmesa"), "Windows": ("wgl",), "Darwin": ("cgl",)}.get(platform.system(), ())
    return ("disable", "disabled", "off", "false", "0", "enable", "enabled", "on", "true", "1", "glfw", "", *extra)


def set_aside_invalid_gl() -> None:
    """Let a process that renders nothing import MuJoCo under a ``MUJOCO_GL`` MuJoCo refuses.

    ``import mujoco`` raises on an unknown ``MUJOCO_GL`` even where nothing renders (the ideal
    engine, MuJoCo's physics); such a value is replaced by ``disable`` (MuJoCo's own "no OpenGL")
    and kept, so that :func:`ensure_backend` refuses it in one line when something does render.
    """
    global _SET_ASIDE
    value = os.environ.get("MUJOCO_GL")
    if value is not None and value.lower() not in valid_gl_values() and _gl_module() is None:
        _SET_ASIDE = value
        os.environ["MUJOCO_GL"] = "disable"


PROBE_TIMEOUT = 120.0
"""Longest wait for the probe's child process [s]."""


def probe(name: str) -> tuple[bool, str]:
    """Try ``MUJOCO_GL`` value ``name`` with a tiny render in a child process: ``(True, renderer string)`` when it
    works, else ``(False, short reason)``."""
    env = dict(os.environ)
    env["MUJOCO_GL"] = name
    env.pop("PYOPENGL_PLATFORM", None)  # let mujoco set the matching one
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=PROBE_TIMEOUT
        )
    except subprocess.TimeoutExpired:
        return False, f"no answer within {PROBE_TIMEOUT:.0f} s"
    except OSError as exc:
        return False, str(exc)
    for line in proc.stdout.splitlines():
        if line.startswith("WALKER_MJ_GL_OK"):
            return True, line[len("WALKER_MJ_GL_OK") :].strip()
    lines = [ln.strip() for ln in (proc.stderr or "").splitlines() if ln.strip()]
    reason = lines[-1] if lines else f"exit status {proc.returncode}"
    return False, shorten(reason)


def shorten(text: str, width: int = 240) -> str:
    """``text`` on one line, at most about ``width`` characters, cut between words (never mid-word)
    with "..." where it was cut."""
    text = " ".join(text.split())
    if len(text) <= width:
        return text
    cut = text.rfind(" ", 0, width)
    return text[: cut if cut > 0 else width].rstrip(" ,;:") + " ..."


def _gl_module():
    """mujoco's gl_context module when mujoco is already imported, else None."""
    if "mujoco" not in sys.modules:
        return None
    try:
        from mujoco.rendering.classic import gl_context
    except ImportError:  # pragma: no cover - older layouts
        return None
    return gl_context


def _install_context(name: str) -> None:
    """Make an already-imported mujoco create ``name`` GL contexts (``name``: one of :data:`CANDIDATES`)."""
    gl_context = _gl_module()
    if gl_context is None:
        return
    current = getattr(gl_context, "_MUJOCO_GL", None)
    if current == name:
        return
    if os.environ.get("PYOPENGL_PLATFORM", name) != name:
        raise RenderError(
            f"mujoco was imported with MUJOCO_GL={current!r} and PyOpenGL is fixed to "
            f"'{os.environ['PYOPENGL_PLATFORM']}'; set MUJOCO_GL={name} before starting"
        )
    try:  # one of CANDIDATES (a user's MUJOCO_GL is never switched): mujoco.egl or mujoco.osmesa
        GLContext = importlib.import_module(f"mujoco.{name}").GLContext
    except ImportError as exc:
        raise RenderError(f"{name} backend failed in this process ({exc}); {INSTALL_HINT}") from None
    gl_context.GLContext = GLContext
    import mujoco  # only now: MUJOCO_GL must be set before mujoco is first imported

    mujoco.GLContext = GLContext


def ensure_backend() -> Backend:
    """Choose and configure the off-screen backend (once per process): the user's ``MUJOCO_GL`` if set, else the
    first of :data:`CANDIDATES` that renders.

    Call this before ``import mujoco`` where possible; it sets ``MUJOCO_GL`` for
    this process when the user did not.

    Raises:
        RenderError: No candidate can render (one line naming the packages).
    """
    global _CHOSEN
    if _CHOSEN is not None:
        return _CHOSEN
    if _SET_ASIDE is not None:
        raise RenderError(
            f"MUJOCO_GL={_SET_ASIDE!r} is not an OpenGL backend MuJoCo knows (on this system: "
            f"{', '.join(v for v in valid_gl_values() if v)}); unset it or choose one; {INSTALL_HINT}"
        )
    user = os.environ.get("MUJOCO_GL", "").strip()
    user_set = bool(user)
    failures = []
    for name in (user,) if user else CANDIDATES:
        ok, info = probe(name)
        if ok:
            if not user_set:
                if _gl_module() is None:
                    os.environ["MUJOCO_GL"] = name
                else:
                    _install_context(name)
            _CHOSEN = Backend(name=name, renderer=info, user_set=user_set)
            return _CHOSEN
        failures.append(f"MUJOCO_GL={name}: {info}")
    raise RenderError(f"no off-screen OpenGL backend could start ({'; '.join(failures)}); {INSTALL_HINT}")
