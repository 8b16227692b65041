"""Nothing outside ``magsat_ros.ros`` (and the ROS benchmarks) imports rclpy: every module of each ROS-free
package is imported, one package after the other, in a fresh interpreter, which must then hold no ROS client
library module (checked after each package, so that the first offender is the one named)."""
from __future__ import annotations

import json
import subprocess
import sys

ROS_FREE = ("core", "sim", "bag", "diagnosis", "campaign", "paper", "cli")
ROS_FREE_MODULES = ("magsat_ros.bench.core", "magsat_ros.bench.diagnose")


def test_ros_free_packages_do_not_import_rclpy() -> None:
    code = (
        "import sys, importlib, json, pkgutil\n"
        "def ros(): return sorted(k for k in sys.modules if k.split('.')[0] in ('rclpy', 'rpyutils', 'rmw'))\n"
        "seen = {}\n"
        f"for name in {ROS_FREE!r}:\n"
        "    pkg = importlib.import_module('magsat_ros.' + name)\n"
        "    for m in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + '.'):\n"
        "        importlib.import_module(m.name)\n"
        "    seen[name] = ros()\n"
        f"for m in {ROS_FREE_MODULES!r}:\n"
        "    importlib.import_module(m)\n"
        "    seen[m] = ros()\n"
        "print(json.dumps(seen))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    seen = json.loads(out.stdout.strip().splitlines()[-1])
    assert set(seen) == set(ROS_FREE) | set(ROS_FREE_MODULES)
    offenders = {name: mods for name, mods in seen.items() if mods}
    assert not offenders, f"ROS modules imported by a ROS-free package (first offender first): {offenders}"
