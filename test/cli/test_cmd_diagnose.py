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
])
def test_bad_arguments_give_one_line_and_exit_2(argv, needle, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]

