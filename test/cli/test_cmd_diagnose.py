"""`magsat flight` / `diagnose` / `validate-diagnosis`: bad input gives one line and exit 2."""
from __future__ import annotations

import pytest

from magsat_ros.cli.main import main


@pytest.mark.parametrize("argv, needle", [
    (["flight", "--effects", "superrotation=9", "-o", "x"], "out of range"),
    (["flight", "--effects", "nonsense", "-o", "x"], "NAME=VALUE"),
    (["flight", "--days", "0", "-o", "x"], "--days"),
    (["diagnose", "no_such_bag"], "no such bag"),
    (["validate-diagnosis", "--cases", "0"], "--cases"),
    (["validate-diagnosis", "--jobs", "0"], "--jobs"),
    (["validate-diagnosis", "--span-days", "2", "1"], "--span-days"),
    (["validate-diagnosis", "--score", "no_such.jsonl"], "--score"),
])
def test_bad_arguments_give_one_line_and_exit_2(argv, needle, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]


# ---- bad flight data: one line naming the problem, exit 2, no traceback
def _diagnose_fails(argv, capsys):
    assert main(argv) == 2
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in cap.err
    return err[0]


def test_bag_without_attitude_or_truth_odometry(tmp_path, capsys):
    """A bag holding only the tachometer topic: neither the definitive attitude nor the graph's truth odometry."""
    from magsat_ros.bag import BagWriter
    from magsat_ros.diagnosis.bagio import TOPICS
    with BagWriter(tmp_path / "bag", custom_data={"epoch_utc": "1979-11-15T00:00:00.000000"}) as w:
        w.add_topic(*TOPICS["tach"])
    line = _diagnose_fails(["diagnose", str(tmp_path / "bag")], capsys)
    assert "no definitive attitude topic" in line and "/magsat/truth/odom" in line


@pytest.fixture(scope="module")
def short_flight():
    from magsat_ros.diagnosis.flight import generate_flight
    return generate_flight({}, 0.06, seed=3)[0]


def test_span_shorter_than_one_arc(short_flight, tmp_path, capsys):
    """0.06 d (86 min) is shorter than one arc of 1.5 orbits (2.4 h): no arc to fit."""
    from magsat_ros.diagnosis.bagio import write_flight_bag
    write_flight_bag(short_flight, tmp_path / "bag")
    line = _diagnose_fails(["diagnose", str(tmp_path / "bag")], capsys)
    assert "arc" in line and "need >= 2" in line


def test_data_that_are_all_gaps(short_flight, tmp_path, capsys):
    """Every definitive-attitude sample lost but the first (the rest of the span one gap)."""
    import dataclasses
    from magsat_ros.diagnosis.bagio import write_flight_bag
    fd = dataclasses.replace(short_flight, t_s=short_flight.t_s[:1], q_BN=short_flight.q_BN[:1])
    write_flight_bag(fd, tmp_path / "bag")
    line = _diagnose_fails(["diagnose", str(tmp_path / "bag")], capsys)
    assert "definitive-attitude samples" in line
