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


class ArgumentError(WalkerError, ValueError):
    """A bad value of a named argument or setting (the message names it)."""


class ArgumentTypeError(WalkerError, TypeError):
    """An argument or setting of the wrong type (the message names it)."""


class StepCountError(ArgumentError, SimulationError):
    """A number of steps out of range: a ValueError naming the argument, and to an engine's caller the
    SimulationError of a walk that cannot be set up."""


class StepCountTypeError(ArgumentTypeError, SimulationError):
    """A number of steps that is no integer: a TypeError naming the argument, and to an engine's caller the
    SimulationError of a walk that cannot be set up."""
