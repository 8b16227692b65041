"""Headless closed-loop simulation (ROS-free): the batched fused simulator and the stepped Plant."""
from __future__ import annotations

from .batch import simulate
from .plant import Plant
from .results import SimResult

__all__ = ["simulate", "Plant", "SimResult"]
