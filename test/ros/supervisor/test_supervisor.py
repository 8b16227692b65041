"""launcher.spawn_policy: children started inside it run under SCHED_BATCH (read back from the child by the
kernel's own report), the calling thread's policy is restored, and off means the default policy."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest

from magsat_ros.ros.supervisor.supervisor import spawn_policy

pytestmark = pytest.mark.skipif(not hasattr(os, "SCHED_BATCH"), reason="no SCHED_BATCH on this OS")

PROBE = "import os; print(os.sched_getscheduler(0))"


def _child_policy() -> int:
    return int(subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, check=True).stdout)


def test_children_started_inside_run_under_sched_batch_and_the_caller_is_restored() -> None:
    before = os.sched_getscheduler(0)
    try:
        os.sched_setscheduler(0, os.SCHED_BATCH, os.sched_param(0))
        os.sched_setscheduler(0, before, os.sched_param(0))
    except OSError:
        pytest.skip("this sandbox forbids switching to SCHED_BATCH (the launcher then keeps the default)")
    with spawn_policy(True):
        inside = _child_policy()
    assert inside == os.SCHED_BATCH
    assert os.sched_getscheduler(0) == before
    with open(f"/proc/{os.getpid()}/task/{os.getpid()}/stat") as f:
        # field 41 of /proc/<pid>/task/<tid>/stat is the policy (after the parenthesised command name)
        policy = int(f.read().rsplit(")", 1)[1].split()[38])
    assert policy == before


def test_off_leaves_the_default_policy() -> None:
    with spawn_policy(False):
        assert _child_policy() == os.sched_getscheduler(0)
