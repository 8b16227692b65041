"""The derived Foxglove channels (ROS-free) and the shipped layout: every field the layout plots is a field of its
channel's schema, and the records hold what they name (the wheel's band about the nominal speed, coil firings)."""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

from magsat_ros.bag import foxglove_views as fv

LAYOUT = Path(__file__).resolve().parents[2] / "foxglove" / "magsat.json"


def test_every_layout_path_is_a_field_of_its_channel() -> None:
    layout = json.loads(LAYOUT.read_text())
    paths = re.findall(r'"(/foxglove/[a-z]+)\.([a-z_A-Z0-9]+)"', json.dumps(layout))
    assert len(paths) >= 10
    for channel, field in paths:
        assert field in fv.CHANNELS[channel][1]["properties"], (channel, field)
    topics = json.dumps(layout["configById"])
    assert '"/foxglove/tf"' in topics and '"/foxglove/log"' in topics


def test_records_hold_what_they_name() -> None:
    w = fv.wheel(1_500_000_000, 2 * math.pi * 25.0, 5.1, 150.0, 1500.0)
    assert w["timestamp"] == {"sec": 1, "nsec": 500_000_000} and math.isclose(w["wheel_speed_rpm"], 1500.0, rel_tol=1e-15)
    assert (w["dump_band_low_rpm"], w["dump_band_high_rpm"]) == (1350.0, 1650.0)
    c = fv.coils(0, (0.0, -12.5, 0.0))
    assert (c["firing_x"], c["firing_y"], c["firing_z"], c["firing"]) == (0, 1, 0, 1) and c["dipole_y_A_m2"] == -12.5
    logs = fv.event_logs(7, [("fault/boom_jam", "boom_jam for=60", {"fault": "boom_jam", "phase": "start"})])
    assert logs == [fv.log(7, "warning", "boom_jam start: boom_jam for=60", "events")]
