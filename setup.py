"""magsat_ros: ament_python layout, so `colcon build` + `ros2 run magsat_ros <node>` and `pip install` both work."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "magsat_ros"

# Node executables: `ros2 run magsat_ros <name>` (colcon puts them in lib/magsat_ros) and `magsat-<name>` (pip).
NODES = {
    "plant": "magsat_ros.ros.nodes.plant:main",
    "ir_scanner": "magsat_ros.ros.nodes.ir_scanner:main",
    "gyro": "magsat_ros.ros.nodes.gyro:main",
    "fsw": "magsat_ros.ros.nodes.fsw:main",
    "ground": "magsat_ros.ros.nodes.ground:main",
    "recorder": "magsat_ros.ros.nodes.recorder:main",
    "replay": "magsat_ros.ros.nodes.replay:main",
    "foxglove_bridge": "magsat_ros.ros.nodes.foxglove_bridge:main",
}

console_scripts = ["magsat = magsat_ros.cli.main:main"]
console_scripts += [f"{name} = {target}" for name, target in NODES.items()]
console_scripts += [f"magsat-{name.replace('_', '-')} = {target}" for name, target in NODES.items()]

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.yaml")),
        ("share/" + PACKAGE + "/launch", glob("launch/*.launch.py")),
        ("share/" + PACKAGE + "/foxglove", glob("foxglove/*.json")),        # the Foxglove layout
    ],
    package_data={PACKAGE: ["data/*"]},
    include_package_data=True,
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="magsat_ros developers",
    maintainer_email="magsat-ros@example.org",
    description="Magsat flight-software-in-the-loop emulator over ROS 2",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": console_scripts},
)
