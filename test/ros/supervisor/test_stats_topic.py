"""The nodes' statistics reach ``magsat launch`` as records on /magsat/stats, not as text on their stdout.

Truth: the run's own arithmetic. A lockstep run of n steps ends with the plant's last record at step n and
sim time n * dt, and every node's final record (sent after its loop ends, acknowledged before the process
exits) arrives; no node writes a statistics line on its stdout (the launcher echoes every stdout line of a
child as ``[node] ...``), and the recorder never records the topic (the bag has no /magsat/stats).
ROS domain 60 + pid % 5.
"""
from __future__ import annotations

import io
import os

import pytest

from magsat_ros.bag.reader import BagReader
from magsat_ros.core.params import load_params

launcher = pytest.importorskip("magsat_ros.ros.supervisor.supervisor")

DOMAIN = 60 + os.getpid() % 5


def test_final_records_arrive_and_no_statistics_text_reaches_stdout(tmp_path):
    days = 0.002                                        # 173 steps
    dt = float(load_params()["control_period_s"])
    n = int(round(days * 86400.0 / dt))
    stream = io.StringIO()
    res = launcher.launch(launcher.LaunchOptions(days=days, domain=DOMAIN, record=str(tmp_path / "bag"),
                                                 stream=stream, progress=False))
    assert res.code == 0, res.message
    assert set(res.stats) == {"plant", "ir_scanner", "gyro", "fsw"}
    assert all(st.get("final") is True for st in res.stats.values()), res.stats
    assert res.steps == n and res.stats["plant"]["done"] is True
    assert res.sim_time_s == pytest.approx(n * dt, abs=1e-9)
    assert res.stats["fsw"]["step"] == n - 1 or res.stats["fsw"]["step"] == n
    text = stream.getvalue()
    assert "MAGSAT_STAT" not in text and '{"node"' not in text, text[-2000:]
    assert "/magsat/stats" not in BagReader(tmp_path / "bag").topics
