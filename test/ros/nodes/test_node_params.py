"""A node declares only its own keys and refuses out-of-range values. A live gyro node is asked through the
ROS parameter services from rclpy (ListParameters, SetParameters, GetParameters), the services `ros2 param`
uses. Truths: the schema's users entries, the schema's range of the key, the value the node was started with."""
from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from magsat_ros.core.schema import load_schema, node_keys

ROOT = Path(__file__).resolve().parents[3]
CONFIG = ROOT / "config" / "magsat.yaml"

CLIENT = textwrap.dedent("""\
    import json, sys, rclpy
    from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
    from rclpy.parameter import Parameter
    rclpy.init()
    node = rclpy.create_node("probe_params")
    def call(srv, name, req):
        cli = node.create_client(srv, name)
        if not cli.wait_for_service(timeout_sec=60.0):
            raise SystemExit(f"no service {name}")
        fut = cli.call_async(req)
        rclpy.spin_until_future_complete(node, fut, timeout_sec=30.0)
        return fut.result()
    names = list(call(ListParameters, "/gyro/list_parameters", ListParameters.Request()).result.names)
    req = SetParameters.Request()
    req.parameters = [Parameter("gyro_noise_deg_s", value=5.0).to_parameter_msg()]
    res = call(SetParameters, "/gyro/set_parameters", req).results[0]
    get = GetParameters.Request()
    get.names = ["gyro_noise_deg_s"]
    after = call(GetParameters, "/gyro/get_parameters", get).values[0].double_value
    print(json.dumps({"names": names, "ok": res.successful, "reason": res.reason, "after": after}))
    """)


def _gyro(env: dict[str, str], *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "magsat_ros.ros.nodes.gyro", "--ros-args", "--params-file",
                             str(CONFIG), *extra], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)


@pytest.fixture(scope="module")
def answers(module_ros_domains):
    env = module_ros_domains.env(module_ros_domains.new())
    node = _gyro(env)
    try:
        out = subprocess.run([sys.executable, "-c", CLIENT], env=env, capture_output=True, text=True, timeout=180)
    finally:
        node.terminate()
        try:
            node.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            node.kill()
            node.communicate()
    assert out.returncode == 0, out.stderr[-800:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_gyro_lists_its_own_parameters_only(answers):
    names = set(answers["names"])
    assert len(names) <= 40
    schema_keys = set(load_schema())
    assert names & schema_keys == set(node_keys("gyro"))        # the schema's users entries, nothing else
    assert "gyro_noise_deg_s" in names and "paper_trace_days" not in names and "bag_chunk_size_bytes" not in names


def test_out_of_range_set_is_refused_with_key_unit_and_range(answers):
    spec = load_schema()["gyro_noise_deg_s"]
    assert answers["ok"] is False
    assert answers["reason"] == (f"gyro_noise_deg_s: 5.0 deg/s is out of range "
                                 f"[{spec.range[0]}, {spec.range[1]}] deg/s")
    assert answers["after"] == spec.default                    # nothing changed


def test_out_of_range_ros_arg_at_start_is_one_line_exit_2(ros_domains):
    node = _gyro(ros_domains.env(ros_domains.new()), "-p", "gyro_noise_deg_s:=5.0")
    _, err = node.communicate(timeout=120)
    assert node.returncode == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1                                     # prefixed with the program's name
    assert lines[0].endswith(": gyro_noise_deg_s: 5.0 deg/s is out of range [0.0, 1.0] deg/s")
