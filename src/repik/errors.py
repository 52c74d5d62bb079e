"""Exceptions of repik.

Only bad arguments raise. A numerical failure while tracking (no convergence, a singular Jacobian, a joint
jump) is reported as a *status* on the result object, never as an exception.
"""

from __future__ import annotations

__all__ = ["InvalidArgumentError", "RepikError"]


class RepikError(Exception):
    """Base class of every exception raised by repik."""


class InvalidArgumentError(RepikError, ValueError):
    """An argument has the wrong shape, type or value.

    The message starts with the argument's name; the command line maps it to the option as typed.

    Parameters
    ----------
    argument : str
        The name of the offending argument (``q_init``, ``family``, ...).
    message : str
        What is wrong with it.

    Attributes
    ----------
    argument : str
        As given: the library's name of the argument (the command line maps it to the option).
    message : str
        As given, without the name.

    Examples
    --------
    >>> import repik
    >>> try:
    ...     repik.families.get_family("cubic")
    ... except repik.InvalidArgumentError as err:
    ...     print(err.argument)
    family
    """

    def __init__(self, argument: str, message: str) -> None:
        self.argument = argument
        self.message = message
        super().__init__(f"{argument}: {message}")
