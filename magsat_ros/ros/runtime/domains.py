"""ROS domain ids: the valid ones on Linux and a process's default.

A DDS participant of domain d listens on UDP ports 7400 + 250 d + ...; on Linux only d in 0-101 and 215-232
keep those ports out of the kernel's ephemeral range (32768-60999), so these are the valid ids (the range the
ROS 2 documentation on ``ROS_DOMAIN_ID`` gives). This module imports nothing of ROS: the launcher, the benchmark
and the test suite's allocator share it.
"""
from __future__ import annotations

import os

__all__ = ["VALID_DOMAINS", "VALID_TEXT", "is_valid_domain", "default_domain"]

VALID_DOMAINS: tuple[int, ...] = tuple(range(0, 102)) + tuple(range(215, 233))
VALID_TEXT = "0-101 or 215-232"


def is_valid_domain(domain: int) -> bool:
    return int(domain) in VALID_DOMAINS


def default_domain() -> int:
    """$ROS_DOMAIN_ID if set, else one of the valid ids derived from this process's pid (two launches started
    side by side rarely share one; give ``--domain`` to be sure)."""
    env = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if env.isdigit():
        return int(env)
    return VALID_DOMAINS[os.getpid() % len(VALID_DOMAINS)]
