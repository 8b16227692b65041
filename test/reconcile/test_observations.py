"""Bad observation files give one line naming what is wrong and exit 2 (checked before any model work); the
uncertainty rules follow their stated closed forms."""
from __future__ import annotations

import math

import pytest
import yaml

from magsat_ros.cli.main import main
from magsat_ros.core.params import load_params
from magsat_ros.reconcile.observations import about_sigma, load_observations, observations_path

GOOD = {"name": "trim", "observable": "trim_boom_length_m", "value": 4.7, "unit": "m",
        "uncertainty": {"kind": "about"}, "epoch": "1980-01-22"}


def _write(tmp_path, **change):
    spec = dict(GOOD, **change)
    p = tmp_path / "obs.yaml"
    p.write_text(yaml.safe_dump({"observations": [spec]}), encoding="utf-8")
    return p


@pytest.mark.parametrize("change, words", [
    ({"observable": "trim_length"}, ["unknown observable", "trim_length"]),
    ({"unit": "cm"}, ["unit 'cm'", "trim_boom_length_m", "'m'"]),
    ({"epoch": "1980-07-01"}, ["1980-07-01", "outside the mission", "1979-11-02..1980-06-11"]),
    ({"epoch": "1979-10-31"}, ["1979-10-31", "outside the mission"]),
    ({"span": ["1979-11-20", "1980-06-20"]}, ["1980-06-20", "outside the mission"]),
    ({"uncertainty": {"kind": "roughly"}}, ["uncertainty needs kind"]),
])
def test_bad_observation_is_one_line_exit_2(capsys, tmp_path, change, words):
    p = _write(tmp_path, **change)
    code = main(["reconcile", "--observations", str(p), "--quick"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "trim" in err and all(w in err for w in words), err


def test_missing_file_and_unknown_effect_are_one_line(capsys, tmp_path):
    assert main(["reconcile", "--observations", str(tmp_path / "nope.yaml"), "--quick"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no such observation file" in err
    assert main(["reconcile", "--effects", "warp_drive", "--quick"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "warp_drive" in err and "density_scale" in err


def test_shipped_file_loads_and_rules_follow_their_closed_forms():
    params = load_params()
    obs = load_observations(observations_path(), params)
    by = {o.name: o for o in obs.observations}
    # "about 4.7 m": half a unit of the last digit; "about 5 deg": 0.5 deg
    assert by["trim_boom_length"].sigma == pytest.approx(0.05)
    assert by["trim_point"].sigma == pytest.approx(0.5)
    assert about_sigma(4.75, 0.5) == pytest.approx(0.005)
    # "of the order of 5 days", factor f: the band's edges 5 f and 5 / f are exactly one sigma in log space
    p = by["long_motion_period"]
    f = float(params["reconcile_order_of_factor"])
    assert p.residual(5.0 * f) == pytest.approx(1.0) and p.residual(5.0 / f) == pytest.approx(-1.0)
    # a date window: zero inside, distance over the edge outside (days since the mission start)
    s = by["singularity"]
    assert s.residual(0.5 * (s.lo + s.hi)) == 0.0
    assert s.residual(s.hi + 2.0) == pytest.approx(2.0 / s.edge)
    # the date's own uncertainty adds the model's slope in quadrature
    o = by["theta_e_onset"]
    assert o.residual(o.value + 1.0, slope_per_day=0.5) == pytest.approx(1.0 / math.hypot(o.sigma, 0.5))


def test_figures_into_a_directory_holding_an_earlier_runs_bags_is_one_line_and_changes_nothing(capsys, tmp_path):
    bag = tmp_path / "reconciled_flight"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("kept\n", encoding="utf-8")
    assert main(["reconcile", "--figures", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "reconciled_flight exists already" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["reconciled_flight"]
    assert (bag / "metadata.yaml").read_text(encoding="utf-8") == "kept\n"
