"""compare_outputs (the substitution's comparator, ROS-free): identical streams give no divergence; an
injected difference is found at its message, field and size; a count mismatch is a divergence."""
from __future__ import annotations

from pathlib import Path

import pytest
from rclpy.serialization import serialize_message
from geometry_msgs.msg import Vector3Stamped

from magsat_ros.bag.reader import BagReader
from magsat_ros.ros.tools.substitute import compare_outputs
from magsat_ros.bag.writer import BagWriter

N = 50


def _cmd(k: int, dz: float = 0.0) -> bytes:
    m = Vector3Stamped()
    m.header.stamp.sec = k
    m.vector.x, m.vector.y, m.vector.z = 0.01 * k, -0.02 * k, 1e-3 * k + dz
    return serialize_message(m)


@pytest.fixture(scope="module")
def metas(tmp_path_factory):
    path = tmp_path_factory.mktemp("cmp") / "b"
    with BagWriter(path) as w:
        w.add_topic("/fsw/cmd", "geometry_msgs/msg/Vector3Stamped")
    return BagReader(path).topics


def test_identical_outputs_do_not_diverge(metas) -> None:
    rec = {"/fsw/cmd": [(k * 10**9, _cmd(k)) for k in range(N)]}
    live = {"/fsw/cmd": [_cmd(k) for k in range(N)]}
    r = compare_outputs(metas, rec, live, 1e-9)
    assert not r["diverged"] and r["first_divergence"] is None and r["identical_messages"] == N


def test_a_changed_output_is_the_first_divergence_with_its_size(metas) -> None:
    rec = {"/fsw/cmd": [(k * 10**9, _cmd(k)) for k in range(N)]}
    live = {"/fsw/cmd": [_cmd(k, dz=(2.5e-4 if k >= 30 else 0.0)) for k in range(N)]}
    r = compare_outputs(metas, rec, live, 1e-9)
    f = r["first_divergence"]
    assert r["diverged"] and f["index"] == 30 and f["field"] == "vector.z" and f["t_s"] == 30.0
    assert f["live"] - f["recorded"] == pytest.approx(2.5e-4, abs=1e-15)
    ch = r["channels"]["/fsw/cmd/vector.z"]
    assert ch["mismatches"] == N - 30 and ch["max_abs_diff"] == pytest.approx(2.5e-4, rel=1e-9)
    assert r["channels"]["/fsw/cmd/vector.x"]["mismatches"] == 0
    # below the tolerance it is not a divergence
    assert not compare_outputs(metas, rec, live, 1e-3)["first_divergence"]


def test_missing_live_outputs_are_a_divergence(metas) -> None:
    rec = {"/fsw/cmd": [(k * 10**9, _cmd(k)) for k in range(N)]}
    r = compare_outputs(metas, rec, {"/fsw/cmd": [_cmd(k) for k in range(N - 3)]}, 1e-9)
    assert r["diverged"] and r["count_mismatch"] == {"/fsw/cmd": {"recorded": N, "live": N - 3}}


def test_nan_means_no_value_equal_on_both_sides_divergent_on_one(metas) -> None:
    nan = float("nan")

    def v(x: float, z: float) -> bytes:
        m = Vector3Stamped()
        m.vector.x, m.vector.z = x, z
        return serialize_message(m)

    rec = lambda b: {"/fsw/cmd": [(0, b)]}  # noqa: E731
    assert not compare_outputs(metas, rec(v(nan, -1.2e-4)), {"/fsw/cmd": [v(nan, -1.2e-4)]}, 0.0)["diverged"]
    changed = compare_outputs(metas, rec(v(nan, -1.2869e-4)), {"/fsw/cmd": [v(nan, -1.9303e-4)]}, 0.0)
    assert changed["diverged"] and changed["first_divergence"]["field"] == "vector.z"
    assert changed["channels"]["/fsw/cmd/vector.z"]["max_abs_diff"] == pytest.approx(1.9303e-4 - 1.2869e-4, rel=1e-9)
    one_nan = compare_outputs(metas, rec(v(1.0, 0.0)), {"/fsw/cmd": [v(nan, 0.0)]}, 0.0)
    assert one_nan["diverged"] and one_nan["first_divergence"]["field"] == "vector.x"
