"""The public API module: every documented entry point is there with its documentation, it pulls in no ROS,
and its calls are the commands' own (a flight written through it reads back through it, sample for sample)."""
from __future__ import annotations

import inspect
import subprocess
import sys
from pathlib import Path

import numpy as np

from magsat_ros import api

ENTRY_POINTS = ("simulate", "load_bag", "flight", "diagnose", "campaign", "paper")


def test_every_documented_entry_point_is_public_and_documented() -> None:
    assert set(ENTRY_POINTS) <= set(api.__all__)
    for name in api.__all__:
        obj = getattr(api, name)
        assert inspect.getdoc(obj), name


def test_the_api_imports_no_ros() -> None:
    code = ("import sys, magsat_ros.api; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosidl_runtime_py')))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stdout + r.stderr


def test_a_flight_written_through_the_api_loads_back_through_it(tmp_path: Path) -> None:
    """Truth: the flight's own summary (samples and messages per topic, as written) against what the bag
    reader finds, and the span asked for."""
    days = 0.01
    s = api.flight(tmp_path / "f", days=days, seed=3)
    data = api.load_bag(tmp_path / "f")
    assert s["messages"] and {k: len(v["t_s"]) for k, v in data.items()} == s["messages"]
    t = np.concatenate([v["t_s"] for v in data.values()])
    assert t.max() - t.min() <= days * 86400.0 + 1e-6
