"""Errors of the bag layer. Each message says what is wrong and where (the bag path, the topic, the type).

The CLI turns any of them (they are MagsatErrors) into one line on stderr and exit status 2.
"""
from __future__ import annotations

from ..core.errors import MagsatError

__all__ = ["BagError", "BagExistsError", "NotABagError", "BagCorruptError", "UnknownTopicError", "BagTypeError"]


class BagError(MagsatError):
    """Base class of every bag-layer error."""


class BagExistsError(BagError, FileExistsError):
    """The output bag exists already; the recorder and the writer never overwrite."""


class NotABagError(BagError, ValueError):
    """The path is neither a rosbag2 directory with .mcap files nor an .mcap file."""


class BagCorruptError(BagError, ValueError):
    """The bag is damaged beyond its first complete chunk (nothing readable)."""


class UnknownTopicError(BagError, KeyError):
    """A requested topic is not in the bag."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class BagTypeError(BagError, TypeError):
    """A topic's message type is unknown (no definition) or not what was asked for."""
