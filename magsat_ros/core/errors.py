"""Errors raised by the ROS-free core. Each message names what is wrong and the valid range."""
from __future__ import annotations

__all__ = ["MagsatError", "ParameterError", "CommandError"]


class MagsatError(Exception):
    """Base class: the CLI turns any MagsatError into one line on stderr and a non-zero exit."""


class ParameterError(MagsatError, ValueError):
    """A configuration key is missing, unknown, of the wrong type or out of range."""


class CommandError(MagsatError, ValueError):
    """A ground command is unknown, malformed or out of range."""
