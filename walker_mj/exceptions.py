"""Exceptions raised by walker_mj.

Every error the package raises on purpose derives from :class:`WalkerError`, so a
caller (and the command line) can catch one base class and print one clear line.
"""


class WalkerError(Exception):
    """Base class of every error raised on purpose by walker_mj."""


class ParamsError(WalkerError, ValueError):
    """Invalid physical parameters (names the offending field)."""


class GaitError(WalkerError, ValueError):
    """A gait file or gait definition is malformed or infeasible."""


class SimulationError(WalkerError):
    """A simulation could not be set up (not raised for falls: those are a status)."""


class RenderError(WalkerError):
    """Off-screen rendering could not start or failed."""


class RobotError(WalkerError, ValueError):
    """A robot description is malformed (names the offending field)."""
