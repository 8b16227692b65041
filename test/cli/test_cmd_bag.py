"""`magsat bag info|export|repair`: reports match the bag; bad input is one line on stderr and exit 2."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from geometry_msgs.msg import Vector3Stamped
from std_msgs.msg import Float64

from magsat_ros.bag.writer import BagWriter
from magsat_ros.cli.main import main

N = 101   # 100 s of log time at 1 Hz on /a, 2 Hz on /v


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("cli") / "bag"
    with BagWriter(path) as w:
        a = w.add_topic("/a", "std_msgs/msg/Float64")
        v = w.add_topic("/v", "geometry_msgs/msg/Vector3Stamped")
        for k in range(N):
            w.write(a, k * 1_000_000_000, serialize_message(Float64(data=k / 4)), 0, k)
        for k in range(2 * N - 1):
            m = Vector3Stamped()
            m.vector.z = float(k)
            m.header.frame_id = "B"
            w.write(v, k * 500_000_000, serialize_message(m), 0, k)
    return path


def _run(args: list[str], capsys) -> tuple[int, str, str]:
    rc = main(args)
    out, err = capsys.readouterr()
    return rc, out, err


def test_info_reports_counts_rates_and_duration(bag: Path, capsys) -> None:
    rc, out, _ = _run(["bag", "info", str(bag), "--json", "--digest"], capsys)
    info = json.loads(out)
    assert rc == 0 and info["message_count"] == 3 * N - 1 and not info["truncated"]
    topics = {t["name"]: t for t in info["topics"]}
    assert topics["/a"]["count"] == N and topics["/v"]["type"] == "geometry_msgs/msg/Vector3Stamped"
    assert topics["/a"]["rate_hz"] == pytest.approx(1.0) and topics["/v"]["rate_hz"] == pytest.approx(2.0)
    assert info["duration_s"] == pytest.approx(100.0)
    assert len(info["digest"]["sha256"]) == 64


def test_export_csv_holds_the_values(bag: Path, tmp_path: Path, capsys) -> None:
    rc, out, _ = _run(["bag", "export", str(bag), "--topics", "/a", "/v", "--format", "csv", "-o", str(tmp_path / "o")],
                      capsys)
    assert rc == 0
    with open(tmp_path / "o" / "v.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * N - 1
    np.testing.assert_array_equal([float(r["vector.z"]) for r in rows], np.arange(2 * N - 1))
    assert rows[3]["header.frame_id"] == "B" and int(rows[3]["log_time_ns"]) == 1_500_000_000
    with open(tmp_path / "o" / "a.csv") as f:
        assert [float(r["data"]) for r in csv.DictReader(f)] == [k / 4 for k in range(N)]


@pytest.mark.parametrize("args, needle", [
    (["bag", "info", "MISSING"], "no such bag"),
    (["bag", "export", "BAG", "--topics", "/nope"], "'/nope' is not in"),
    (["bag", "export", "BAG", "--format", "parquet"], "only export format is csv"),
    (["bag", "info", "NOTBAG"], "bad magic"),
    (["bag", "repair", "BAG", "-o", "BAG"], "exists already, not overwriting"),
])
def test_bad_input_is_one_clear_line_and_exit_2(bag: Path, tmp_path: Path, capsys, args, needle) -> None:
    (tmp_path / "notbag.mcap").write_text("hello")
    args = [{"MISSING": str(tmp_path / "missing"), "BAG": str(bag), "NOTBAG": str(tmp_path / "notbag.mcap")}.get(a, a)
            for a in args]
    rc, _out, err = _run(args, capsys)
    assert rc == 2
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err
