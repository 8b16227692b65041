"""The engine's kernel-cache marker: valid across a copy of the package, stale after any source change."""
from __future__ import annotations

import os
import shutil

from magsat_ros.core import kernel_cache as kc


def _package(root):
    pkg = root / "pkg"
    for d, names in (("core", ("frames", "dynamics", "params")), ("sim", ("plant",))):
        (pkg / d / "__pycache__").mkdir(parents=True)
        for n in names:
            (pkg / d / f"{n}.py").write_text(f"# {n}\n")
            (pkg / d / "__pycache__" / f"{n}.f-1.py311.nbi").write_bytes(b"index")
            (pkg / d / "__pycache__" / f"{n}.f-1.py311.1.nbc").write_bytes(b"code")
    return pkg


def test_a_marked_cache_survives_a_copy_with_new_modification_times(tmp_path):
    pkg = _package(tmp_path)
    kc.write_marker(pkg)
    copy = tmp_path / "install" / "pkg"
    shutil.copytree(pkg, copy)                       # copies contents; times as the copy sets them
    for f in copy.rglob("*.py"):
        os.utime(f, ns=(1_000_000_000, 1_000_000_000))
    assert kc.cache_is_fresh(copy)
    kc.invalidate_stale(copy)
    assert len(list(copy.rglob("*.nb[ic]"))) == 8    # nothing dropped


def test_a_source_change_drops_the_engine_caches_and_only_those(tmp_path):
    pkg = _package(tmp_path)
    kc.write_marker(pkg)
    (pkg / "sim" / "plant.py").write_text("# plant, changed\n")
    assert not kc.cache_is_fresh(pkg)
    kc.invalidate_stale(pkg)
    left = sorted(f.name for f in pkg.rglob("*.nb[ic]"))
    assert left == ["params.f-1.py311.1.nbc", "params.f-1.py311.nbi"]   # a module without cross-module kernels
    assert kc.cache_is_fresh(pkg)                    # re-marked for the caches compiled from now on


def test_the_earlier_marker_of_modification_times_is_accepted_while_it_matches(tmp_path):
    pkg = _package(tmp_path)
    marker = pkg / kc.MARKER
    marker.write_text("|".join(f"{f.name}:{f.stat().st_mtime_ns}:{f.stat().st_size}"
                               for d in ("core", "sim") for f in sorted((pkg / d).glob("*.py"))))
    assert kc.cache_is_fresh(pkg)
    os.utime(pkg / "core" / "frames.py", ns=(1, 1))
    assert not kc.cache_is_fresh(pkg)
