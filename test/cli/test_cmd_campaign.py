"""`magsat campaign`: the CLI's results file equals the library run bit for bit (locally and through a Dask
scheduler address), --rerun reports bit identity, the figures are PNG files, bad input is one line."""
from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from magsat_ros.campaign import read_results, run_campaign, spec_from_dict
from magsat_ros.campaign.report import compare_outputs
from magsat_ros.cli.main import main

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
DOC = {"campaign": {
    "name": "cli", "seed": 99, "members": 3, "batch_size": 2, "days": 600.0 / 86400.0, "record_every": 20,
    "dispersions": {"inertia_Iyy_kg_m2": {"dist": "normal", "sigma": 6.0},
                    "initial_yaw_deg": {"dist": "uniform", "low": -1.0, "high": 1.0}}}}


@pytest.fixture(scope="module")
def spec_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    p = tmp_path_factory.mktemp("spec") / "cli.yaml"
    p.write_text(yaml.safe_dump(DOC))
    return p


def test_cli_run_writes_the_library_results_and_figures(spec_file: Path, tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["campaign", str(spec_file), "--out", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["members"] == 3 and report["batches"] == 2 and report["scheduler"] == "local"
    stored = read_results(report["results"])
    assert compare_outputs(stored.output, run_campaign(spec_from_dict(DOC)).output) == []
    for f in report["figures"].values():
        assert Path(f).read_bytes()[:8] == PNG_SIGNATURE
    assert set(report["figures"]) == {"drift_histogram", "pitch_axis_envelope", "dump_counts"}
    assert report["summary"]["metrics"]["dump_count"]["n"] == 3

    assert main(["campaign", str(spec_file), "--out", str(out), "--rerun", "2", "--json"]) == 0
    rerun = json.loads(capsys.readouterr().out)
    assert rerun["bit_identical"] is True and rerun["differs"] == []
    assert rerun["sim_seed"] == int(stored.output.sim_seed[2])

    assert main(["campaign", str(spec_file), "--out", str(out), "--rerun", "3"]) == 2
    assert "member: 3 is out of range [0, 2]" in capsys.readouterr().err


def test_cli_scheduler_address_runs_on_the_cluster(spec_file: Path, tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                      host="127.0.0.1", dashboard_address=None) as cluster:
        assert main(["campaign", str(spec_file), "--out", str(tmp_path), "--json",
                     "--scheduler", cluster.scheduler_address]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["scheduler"].startswith("tcp://127.0.0.1:")
    assert compare_outputs(read_results(report["results"]).output,
                           run_campaign(spec_from_dict(DOC)).output) == []


def test_cli_bad_scheduler_is_one_line(spec_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["campaign", str(spec_file), "--out", str(tmp_path), "--scheduler", "localhost:8786"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "magsat campaign: --scheduler: expected an address like tcp://HOST:PORT, got 'localhost:8786'"
