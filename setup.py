"""magsat_ros: ament_python layout, so `colcon build` + `ros2 run magsat_ros <node>` and `pip install` both work."""
from glob import glob
from pathlib import Path

from setuptools import find_packages, setup
from setuptools.command.build_py import build_py as _build_py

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

def _kernel_cache_module():
    """core/kernel_cache.py, loaded alone (importing the package would load numba and its kernels)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("_magsat_kernel_cache",
                                                  Path(__file__).resolve().parent / PACKAGE / "core" / "kernel_cache.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class build_py(_build_py):
    """The standard build, plus the compiled-kernel cache found beside the sources.

    ``python -m magsat_ros.sim.warm`` (run by ``make venv``) fills numba's cache in each module's __pycache__.
    Shipped with the package, it lets an installed node (colcon install space, wheel) load compiled kernels on its
    first start instead of compiling them. numba keys each entry by the source file's content hash and the CPU,
    so an entry from another source version or another machine is not used, only recompiled over.
    """

    def run(self) -> None:
        super().run()
        kc = _kernel_cache_module()
        src, dst = Path(self.get_package_dir(PACKAGE)), Path(self.build_lib, PACKAGE)
        # the engine's caches only while they match the sources (else the install would mark stale code fresh)
        stale = set() if kc.cache_is_fresh(src) else {f.resolve() for f in kc.engine_cache_files(src)}
        copied = 0
        for package in self.packages or []:
            cache = Path(self.get_package_dir(package)) / "__pycache__"
            files = sorted(f for f in cache.glob("*") if f.suffix in kc.CACHE_SUFFIXES and f.resolve() not in stale) \
                if cache.is_dir() else []
            if not files:
                continue
            target = Path(self.build_lib, *package.split("."), "__pycache__")
            target.mkdir(parents=True, exist_ok=True)
            for f in files:
                self.copy_file(str(f), str(target / f.name))
                copied += 1
        if not stale and copied:
            kc.write_marker(dst)      # the built copy's own marker (contents, not modification times)
        if copied == 0:
            print(f"{PACKAGE}: no compiled-kernel cache beside the sources (python -m magsat_ros.sim.warm fills it); "
                  "installed nodes compile their kernels on their first start")


setup(
    name=PACKAGE,
    cmdclass={"build_py": build_py},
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
