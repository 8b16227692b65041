"""`magsat paper`: bad arguments give one clear line and exit 2; a --quick run writes the figures and one
table row per seed statement."""
from __future__ import annotations

import json

import pytest

from magsat_ros.paper import seed_table
from magsat_ros.cli.main import main


def _one_line_error(capsys, argv):
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    return err


def test_out_that_is_a_file_is_one_line_error(capsys, tmp_path):
    f = tmp_path / "not_a_dir"
    f.write_text("x")
    err = _one_line_error(capsys, ["paper", "--quick", "--out", str(f)])
    assert "--out" in err and "not a directory" in err


def test_missing_params_file_is_one_line_error(capsys, tmp_path):
    err = _one_line_error(capsys, ["paper", "--quick", "--params", str(tmp_path / "nope.yaml")])
    assert "no such parameter file" in err


def test_unknown_option_is_one_line_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["paper", "--bogus"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--bogus" in err


def test_quick_run_writes_png_figures_and_a_row_per_seed_statement(capsys, tmp_path):
    assert main(["paper", "--quick", "--json", "--out", str(tmp_path)]) == 0
    report = json.loads(capsys.readouterr().out)
    keys = [r["key"] for r in report["rows"]]
    assert keys == [r["key"] for r in seed_table.load_seed_numbers()]
    assert report["summary"]["not computed"] == 0
    by_key = {r["key"]: r for r in report["rows"]}
    # the seed's internally inconsistent trim lengths are reported as such
    assert by_key["trim_boom_eq8_9_m"]["verdict"] == "agrees"
    assert by_key["trim_boom_flight_m"]["verdict"] == "differs"
    for name in ("fig6_equilibrium_pitch_mission.png", "fig4_5_instantaneous_pitch.png",
                 "fig8_11_pitch_axis_traces.png", "fig11_elliptic_traces.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20000
    assert set(report["panel_fit"]) >= {"seed", "panel_fit"}
