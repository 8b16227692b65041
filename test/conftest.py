"""Shared test infrastructure: one ROS domain allocator and the teardown of every process a test starts.

ROS domains: every graph a test starts gets its own ``ROS_DOMAIN_ID`` from :class:`DomainAllocator`, never a
number written in a test. Domains come from the ranges whose DDS ports stay below Linux's ephemeral port range
with Fast DDS (0-101 and 215-232). Each one is claimed with an exclusive ``flock`` on a file in the temporary
directory, held until the test that asked for it ends, so that two test sessions on one machine (or two workers
of one session) never share a domain; within a session the allocator walks round the ranges from a
pid-derived start, so a domain just released is the last one to come back. Discovery is always localhost-only.

Processes: the ``procs`` fixture starts subprocesses in their own process group and, when the test ends,
passed or failed, stops every group still running (SIGINT, then SIGKILL), so a graph's nodes never outlive the
test that started them.
"""
from __future__ import annotations

import fcntl
import os
import signal
import subprocess
import tempfile
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import IO, Any

import pytest

from magsat_ros.ros.runtime.domains import VALID_DOMAINS

LOCK_DIR = Path(tempfile.gettempdir()) / "magsat_ros-test-domains"


class DomainAllocator:
    """Hands out ROS domain ids that no other running test or test session holds."""

    def __init__(self, lock_dir: Path = LOCK_DIR) -> None:
        self._dir = lock_dir
        self._dir.mkdir(parents=True, exist_ok=True)
        self._held: dict[int, IO[str]] = {}
        self._next = (os.getpid() * 7919) % len(VALID_DOMAINS)

    def new(self) -> int:
        for _ in range(len(VALID_DOMAINS)):
            d = VALID_DOMAINS[self._next % len(VALID_DOMAINS)]
            self._next += 1
            if d in self._held:
                continue
            f = open(self._dir / f"domain-{d}.lock", "w")  # noqa: SIM115 - held open as the claim
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                f.close()
                continue
            self._held[d] = f
            return d
        raise RuntimeError(f"no free ROS domain among the {len(VALID_DOMAINS)} valid ones")

    def release(self, domain: int) -> None:
        f = self._held.pop(domain, None)
        if f is not None:
            f.close()

    def release_all(self) -> None:
        for d in list(self._held):
            self.release(d)

    @staticmethod
    def env(domain: int, **extra: str) -> dict[str, str]:
        """The environment of a process on ``domain``: localhost-only discovery, unbuffered output."""
        env = dict(os.environ)
        env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
        env.pop("ROS_LOCALHOST_ONLY", None)
        env.update(extra)
        return env


_ALLOCATOR = DomainAllocator()
# the test process itself (in-process rclpy, and any subprocess that inherits the environment): a private domain
os.environ["ROS_DOMAIN_ID"] = str(_ALLOCATOR.new())
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"


class Domains:
    """Per-test view of the allocator: ``new()`` claims a domain, released when the test (or fixture) ends."""

    def __init__(self, alloc: DomainAllocator) -> None:
        self._alloc = alloc
        self.taken: list[int] = []

    def new(self) -> int:
        d = self._alloc.new()
        self.taken.append(d)
        return d

    env = staticmethod(DomainAllocator.env)

    def close(self) -> None:
        for d in self.taken:
            self._alloc.release(d)
        self.taken.clear()


@pytest.fixture
def ros_domains() -> Iterator[Domains]:
    """Claim as many domains as the test needs with ``ros_domains.new()``; ``ros_domains.env(d)`` is the env."""
    doms = Domains(_ALLOCATOR)
    yield doms
    doms.close()


@pytest.fixture(scope="module")
def module_ros_domains() -> Iterator[Domains]:
    """The same for module-scoped fixtures (a recorded run shared by the tests of one module)."""
    doms = Domains(_ALLOCATOR)
    yield doms
    doms.close()


@pytest.fixture(scope="session")
def recorded_lockstep_runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    """Two recorded lockstep runs of the default graph for 0.001 d (86 steps), ``magsat launch --record`` as the
    CLI runs it (``launch``), into ``DIR/a`` and ``DIR/b``: (DIR, {"a": LaunchResult, "b": LaunchResult}).
    Started once per session: the bag tests (test/bag/test_bag_lockstep.py) check them, and the composed
    graph's test (test/ros/supervisor/test_composed.py) compares its own bag with ``a``."""
    from magsat_ros.ros.supervisor.supervisor import LaunchOptions, launch

    tmp = tmp_path_factory.mktemp("lockstep")
    doms = Domains(_ALLOCATOR)
    try:
        runs = {name: launch(LaunchOptions(days=LOCKSTEP_RUN_DAYS, domain=doms.new(), record=str(tmp / name),
                                           progress=False)) for name in ("a", "b")}
    finally:
        doms.close()
    return tmp, runs


LOCKSTEP_RUN_DAYS = 0.001


@pytest.fixture
def ros_domain(ros_domains: Domains) -> int:
    """One private ROS domain for this test."""
    return ros_domains.new()


class Processes:
    """Starts subprocesses in their own process group; ``stop_all`` ends every group still running."""

    def __init__(self) -> None:
        self.started: list[subprocess.Popen[Any]] = []

    def popen(self, cmd: Sequence[str], **kw: Any) -> subprocess.Popen[Any]:
        kw.setdefault("start_new_session", True)
        p = subprocess.Popen(list(cmd), **kw)
        self.started.append(p)
        return p

    def stop_all(self, grace_s: float = 10.0) -> None:
        live = [p for p in self.started if p.poll() is None]
        for p in live:
            _signal_group(p, signal.SIGINT)
        deadline = time.monotonic() + grace_s
        for p in live:
            try:
                p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
        for p in self.started:
            # the group too: a launcher that exited may have left a node behind
            _signal_group(p, signal.SIGKILL)
            if p.poll() is None:
                p.wait()
            for f in (p.stdout, p.stderr, p.stdin):
                if f is not None:
                    f.close()
        self.started.clear()


def _signal_group(p: subprocess.Popen[Any], sig: int) -> None:
    try:
        os.killpg(p.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


@pytest.fixture
def procs() -> Iterator[Processes]:
    """``procs.popen(cmd, ...)``: a subprocess stopped (with everything it started) when the test ends."""
    p = Processes()
    try:
        yield p
    finally:
        p.stop_all()


@pytest.fixture(scope="module")
def module_procs() -> Iterator[Processes]:
    p = Processes()
    try:
        yield p
    finally:
        p.stop_all()



# ---------------------------------------------------------------- Basilisk tests must run where bsk is installed
def _bsk_installed() -> bool:
    from importlib import metadata

    try:
        metadata.distribution("bsk")
    except metadata.PackageNotFoundError:
        return False
    return True


_BSK_SKIPPED: list[str] = []


def _is_basilisk_test(nodeid: str, reason: str) -> bool:
    return "basilisk" in nodeid.lower() or "basilisk" in reason.lower()


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    if report.skipped and _is_basilisk_test(report.nodeid, str(report.longrepr)):
        _BSK_SKIPPED.append(report.nodeid)


def pytest_collectreport(report: pytest.CollectReport) -> None:
    if report.skipped and _is_basilisk_test(report.nodeid, str(report.longrepr)):
        _BSK_SKIPPED.append(report.nodeid)


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    _ALLOCATOR.release_all()
    if _BSK_SKIPPED and _bsk_installed():
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
        tr = session.config.pluginmanager.get_plugin("terminalreporter")
        msg = (f"the Basilisk tests skipped although bsk is installed ({len(_BSK_SKIPPED)}: "
               f"{', '.join(_BSK_SKIPPED[:3])}); run with -rs for the reason")
        if tr is not None:
            tr.ensure_newline()
            tr.write_line(f"FAILED: {msg}", red=True)
        else:
            print(f"FAILED: {msg}")
