"""Valid ROS domain ids, against the DDS-RTPS well-known port mapping (RTPS 2.x section 9.6.1.1: PB 7400, DG 250,
PG 2, offsets d0 0 .. d3 11) and Linux's default ephemeral port range 32768-60999: a domain is valid when the
ports of its first participant lie wholly below or wholly above that range and under 65536."""
from __future__ import annotations

import os

import pytest

from magsat_ros.ros.runtime import domains

PB, DG, PG, D3 = 7400, 250, 2, 11
EPHEMERAL = range(32768, 61000)


def _ports(domain: int, participant: int = 0) -> list[int]:
    base = PB + DG * domain
    return [base, base + 10 + PG * participant, base + 1, base + D3 + PG * participant]


def test_valid_ids_are_those_whose_ports_avoid_the_ephemeral_range() -> None:
    from_ports = [d for d in range(0, 233)
                  if all(p not in EPHEMERAL and p < 65536 for p in _ports(d))]
    assert tuple(from_ports) == domains.VALID_DOMAINS


def test_the_pid_derived_default_is_always_valid(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    for pid in range(0, 1000):
        monkeypatch.setattr(os, "getpid", lambda pid=pid: pid)
        assert domains.is_valid_domain(domains.default_domain())
    monkeypatch.setenv("ROS_DOMAIN_ID", "42")
    assert domains.default_domain() == 42
