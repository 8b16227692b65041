"""`ros2 run` layout: colcon builds the package, and every node executable resolves through the ament index.

ros2run resolves `ros2 run PKG EXE` as ``get_package_prefix(PKG) + /lib/PKG/EXE`` (must be an executable file)
after the install space is sourced (AMENT_PREFIX_PATH, PYTHONPATH). The test does exactly that with
ament_index_python, runs each executable's --help from the install space (the entry point imports the
installed package, not the source tree), and runs the resolved ``plant`` for real on its own ROS domain: it
reads the installed share/magsat_ros/config/magsat.yaml through --params-file, builds the plant and, alone on
the domain, stops after graph_wait_s naming its missing partners (exit status 3).
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from magsat_ros.bench.core import colcon_build, install_env
from magsat_ros.core import kernel_cache

REPO = Path(__file__).resolve().parents[1]
NODES = ["plant", "ir_scanner", "gyro", "fsw", "ground", "recorder", "replay", "foxglove_bridge"]


@pytest.fixture(scope="module")
def install(tmp_path_factory):
    work = tmp_path_factory.mktemp("colcon")
    res = colcon_build(REPO, work, timeout_s=300)
    if res is None:
        pytest.fail("colcon is not installed (requirements.txt pins colcon-core)")
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return work / "install"


def resolve(env: dict[str, str], package: str, *exes: str) -> list[Path]:
    """Each executable as ros2run finds it, resolved in one process with the sourced environment."""
    code = ("import os, sys; from ament_index_python.packages import get_package_prefix\n"
            "for exe in sys.argv[2:]:\n"
            "    p = os.path.join(get_package_prefix(sys.argv[1]), 'lib', sys.argv[1], exe)\n"
            "    assert os.path.isfile(p) and os.access(p, os.X_OK), p\n"
            "    print(p)")
    out = subprocess.run([sys.executable, "-c", code, package, *exes], env=env, capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    paths = [Path(line) for line in out.stdout.splitlines()]
    assert len(paths) == len(exes), out.stdout
    return paths


def test_the_install_space_carries_the_kernel_cache_and_keeps_it(install):
    """The build ships numba's cache that ``make venv`` wrote beside the sources (setup.py's build_py), with a marker
    of its own: the installed package accepts it, and importing its engine there drops none of the shipped entries
    (a marker of modification times would not survive the copy, and every engine entry would be deleted)."""
    src = REPO / "magsat_ros"
    if not (kernel_cache.cache_is_fresh(src) and kernel_cache.engine_cache_files(src)):
        pytest.skip("the source tree's kernel cache is not warm (python -m magsat_ros.sim.warm, run by make venv)")
    site = next((install / "magsat_ros").glob("lib/python3*/site-packages")) / "magsat_ros"
    shipped = sorted(str(p.relative_to(site)) for p in site.rglob("*.nbi"))
    source = sorted(str(p.relative_to(src)) for p in src.rglob("*.nbi"))
    assert shipped and set(shipped) <= set(source), set(shipped) ^ set(source)
    assert any(n.startswith("sim/") for n in shipped) and any(n.startswith("core/__pycache__/dynamics.") for n in shipped)
    assert kernel_cache.cache_is_fresh(site)
    res = subprocess.run([sys.executable, "-c", "import magsat_ros.core.frames, magsat_ros.sim.plant"],
                         env=install_env(install), capture_output=True, text=True, timeout=120, cwd=install)
    assert res.returncode == 0, res.stderr[-2000:]
    assert sorted(str(p.relative_to(site)) for p in site.rglob("*.nbi")) == shipped


def test_every_node_resolves_through_the_ament_index_and_runs_from_the_install_space(install, procs):
    env = install_env(install)
    share = install / "magsat_ros" / "share"
    assert (share / "ament_index" / "resource_index" / "packages" / "magsat_ros").is_file()
    assert (share / "magsat_ros" / "package.xml").is_file()
    assert (share / "magsat_ros" / "launch" / "magsat.launch.py").is_file()      # for `ros2 launch` users
    assert (share / "magsat_ros" / "foxglove" / "magsat.json").is_file()         # the Foxglove layout
    paths = resolve(env, "magsat_ros", *NODES)
    assert all(path.parent == install / "magsat_ros" / "lib" / "magsat_ros" for path in paths), paths
    # every executable's --help, all at once
    runs = {exe: procs.popen([str(path), "--help"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True) for exe, path in zip(NODES, paths)}
    for exe, proc in runs.items():
        out, err = proc.communicate(timeout=120)
        assert proc.returncode == 0, (exe, err[-2000:])
        assert "usage" in out.lower(), exe
    # the installed package is the one that runs, not the source tree
    where = subprocess.run([sys.executable, "-c", "import magsat_ros; print(magsat_ros.__file__)"], env=env,
                           capture_output=True, text=True, timeout=60, cwd=install)
    assert str(install) in where.stdout


def test_resolved_plant_reads_the_installed_config_and_names_its_missing_partners(install, ros_domain):
    env = install_env(install)
    env.update(ROS_DOMAIN_ID=str(ros_domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    (plant,) = resolve(env, "magsat_ros", "plant")
    cfg = install / "magsat_ros" / "share" / "magsat_ros" / "config" / "magsat.yaml"
    res = subprocess.run([str(plant), "--ros-args", "--params-file", str(cfg), "-p", "graph_wait_s:=2.0"], env=env,
                         capture_output=True, text=True, timeout=120, cwd=install)
    assert res.returncode == 3, res.stderr[-2000:]
    assert "missing node(s) ir_scanner, gyro, fsw" in res.stderr
