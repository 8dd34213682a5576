"""Feedback controllers."""

from walker_mj.control.hzd import HZDController

__all__ = ["HZDController"]
