"""The core and the headless simulator never import rclpy (checked in a fresh interpreter)."""
from __future__ import annotations

import subprocess
import sys


def test_core_and_sim_do_not_import_rclpy() -> None:
    code = (
        "import sys, importlib, pkgutil\n"
        "import magsat_ros.core, magsat_ros.sim\n"
        "for pkg in (magsat_ros.core, magsat_ros.sim):\n"
        "    for m in pkgutil.iter_modules(pkg.__path__):\n"
        "        importlib.import_module(pkg.__name__ + '.' + m.name)\n"
        "bad = sorted(k for k in sys.modules if k == 'rclpy' or k.startswith('rclpy.') or k.startswith('rcl'))\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "", f"ROS modules imported by the core: {out.stdout.strip()}"
