"""Feedback controllers behind one seam (:class:`Controller`)."""

from walker_mj.control.base import Controller
from walker_mj.control.hzd import HZDController

__all__ = ["Controller", "HZDController"]
