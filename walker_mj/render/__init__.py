"""Off-screen rendering (EGL, else OSMesa) of walking runs to mp4, with an optional ghost.

Importing this package does not import mujoco; :func:`ensure_backend` (called by every render entry point) chooses the
OpenGL backend and sets ``MUJOCO_GL`` before mujoco is imported when it can.  Modules: :mod:`.backend` (backend choice),
:mod:`.video` (renderer, frames, mp4 writing), :mod:`.ghost` (the ideal model's translucent figure)."""

from walker_mj.render.backend import Backend, ensure_backend

__all__ = ["Backend", "ensure_backend"]
