"""Feedback controllers behind one seam (:class:`Controller`)."""

from walker_mj.control.base import Controller
from walker_mj.control.hzd import HZDController
from walker_mj.control.hzd_fast import FastHZD

__all__ = ["Controller", "FastHZD", "HZDController"]
