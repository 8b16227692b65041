"""``magsat launch --composed --mission``: the mission's commands, the end at reentry, checkpoints and resume.

A shortened, fast-decaying configuration (a 300 x 304 km orbit, Cd A/m 0.5 m^2/kg, reentry at 300 km: about
1,640 steps) with the mission's own settings otherwise (NRLMSIS, IGRF, drag decay, decimated recording) and
three of the mission script's commands moved into that span (every command of the script: accepted by the flight
logic, without ROS). Truths: the headless core's ``run_length`` (the reentry's step), the decimation's window
count, the uninterrupted run's digest, the plant's recorded density, and the bag untouched by a refusal.
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from magsat_ros.core.params import default_config_path, load_params

PY = sys.executable
CFG = Path(default_config_path()).parent
CHECKPOINT_S = 600.0
DECIMATE_S = 60.0


def _config(tmp: Path) -> Path:
    doc = yaml.safe_load((CFG / "mission.yaml").read_text())
    doc["/**"]["ros__parameters"].update(orbit_cd_area_over_mass_m2_kg=0.5, orbit_reentry_altitude_km=300.0,
                                         orbit_perigee_altitude_km=300.0, orbit_apogee_altitude_km=304.0)
    doc["/launch"] = {"ros__parameters": {"mission_checkpoint_period_s": CHECKPOINT_S}}
    path = tmp / "mission_fast.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def _mission_commands() -> list[str]:
    return [ln.split(None, 2)[2].strip() for ln in (CFG / "mission_commands.txt").read_text().splitlines()
            if ln.split("#", 1)[0].strip()]


def _script(tmp: Path) -> tuple[Path, list[str]]:
    """Three of the mission script's commands (a boom trim, the positive and the negative pitch bias around the
    singularity) moved to t = 300, 700, 1100 s (the run lasts ~1,640 s; the checkpoint at 600 s falls between)."""
    all_cmds = _mission_commands()
    cmds = [all_cmds[0], next(c for c in all_cmds if c == "pitch_bias 8.0"),
            next(c for c in all_cmds if c == "pitch_bias -8.0")]
    path = tmp / "mission_fast.txt"
    path.write_text("".join(f"at {300 + 400 * i} {c}\n" for i, c in enumerate(cmds)))
    return path, cmds


def test_every_mission_command_is_accepted_by_the_flight_logic():
    """The shipped script parses (console language, ranges) and the flight logic accepts each of its commands."""
    from magsat_ros.core.flight_logic import FlightLogic
    from magsat_ros.core.ground_commands import parse_script

    params = load_params(str(CFG / "mission.yaml"))
    entries = parse_script((CFG / "mission_commands.txt").read_text(), params)
    assert len(entries) == len(_mission_commands()) >= 8
    logic = FlightLogic(params)
    for _t, cmd in entries:
        assert logic.apply_command(cmd.name, cmd.value)[0], cmd
    assert logic.status()["boom_length_cmd_m"] == 4.7 and logic.status()["pitch_bias_deg"] == -2.0
    t = [t for t, _c in entries]
    assert t == sorted(t) and all(x % 86400.0 for x in t)     # none on a checkpoint instant


def _env(domain: int) -> dict[str, str]:
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                PYTHONUNBUFFERED="1")


def _launch_cmd(domain: int, cfg: Path, script: Path, *extra: str) -> list[str]:
    return [PY, "-m", "magsat_ros.cli.main", "launch", "--composed", "--mission", "--config", str(cfg),
            "--script", str(script), "--domain", str(domain), *extra]


def _checkpoint_step(bag: Path) -> int | None:
    try:
        with np.load(bag / "mission_checkpoint.npz") as z:
            return int(json.loads(z["meta"].tobytes().decode())["step"])
    except (OSError, ValueError, KeyError):
        return None


@pytest.fixture(scope="module")
def mission_run(tmp_path_factory, module_ros_domains):
    tmp = tmp_path_factory.mktemp("mission")
    cfg = _config(tmp)
    script, cmds = _script(tmp)
    bag = tmp / "whole"
    d = module_ros_domains.new()
    r = subprocess.run(_launch_cmd(d, cfg, script, "--record", str(bag)), env=_env(d), capture_output=True,
                       text=True, timeout=240)
    return {"tmp": tmp, "cfg": cfg, "script": script, "cmds": cmds, "bag": bag, "run": r}


def test_mission_commands_accepted_and_the_run_ends_at_reentry(mission_run):
    from magsat_ros.bag.load import load_bag
    from magsat_ros.sim.plant import run_length

    r = mission_run["run"]
    assert r.returncode == 0, r.stderr[-3000:]
    assert "refused" not in r.stdout + r.stderr and "REJECTED" not in r.stderr
    params = load_params(str(mission_run["cfg"]))
    n_end, event = run_length(params, int(400 * 86400))
    assert event is not None and 1000 < n_end < 3000          # the headless core's reentry ends the run
    assert f"done: {n_end} steps" in r.stderr
    data = load_bag(mission_run["bag"], ["/magsat/truth/odom", "/magsat/ground/boom_length",
                                         "/magsat/ground/pitch_bias"])
    odom = data["/magsat/truth/odom"]
    stamps = odom["header.stamp.sec"] + 1e-9 * odom["header.stamp.nanosec"]
    assert stamps[-1] <= n_end * float(params["control_period_s"]) < stamps[-1] + DECIMATE_S
    assert stamps.size == n_end // int(DECIMATE_S) + 1         # one truth sample per 60-s window
    sent = {"boom": list(data["/magsat/ground/boom_length"]["data"]),
            "pitch_bias": list(data["/magsat/ground/pitch_bias"]["data"])}
    want = {"boom": [float(c.split()[1]) for c in mission_run["cmds"] if c.startswith("boom")],
            "pitch_bias": [float(c.split()[1]) for c in mission_run["cmds"] if c.startswith("pitch_bias")]}
    assert sent["boom"] == want["boom"]
    assert np.allclose(np.degrees(sent["pitch_bias"]), want["pitch_bias"], atol=1e-9)
    for ln in r.stderr.splitlines():                         # each command acknowledged by the fsw as accepted
        if "[ground] at " in ln and " s: " in ln:
            assert "accepted" in ln, ln


def test_interrupted_and_resumed_run_equals_the_uninterrupted_one(mission_run, ros_domains):
    from magsat_ros.bag import bag_digest

    bag = mission_run["tmp"] / "resumed"
    d = ros_domains.new()
    p = subprocess.Popen(_launch_cmd(d, mission_run["cfg"], mission_run["script"], "--record", str(bag)),
                         env=_env(d), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while _checkpoint_step(bag) != int(CHECKPOINT_S) and time.monotonic() - t0 < 180 and p.poll() is None:
        time.sleep(0.1)
    assert _checkpoint_step(bag) == int(CHECKPOINT_S)
    p.send_signal(signal.SIGINT)
    _out, err = p.communicate(timeout=60)
    assert p.returncode == 130, err[-2000:]
    r = subprocess.run(_launch_cmd(d, mission_run["cfg"], mission_run["script"], "--resume", str(bag)),
                       env=_env(d), capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "resuming" in r.stderr and not Path(str(bag) + ".interrupted").exists()
    a, b = bag_digest(mission_run["bag"]), bag_digest(bag)
    assert a["sha256"] == b["sha256"], {t: (a["topics"].get(t), b["topics"].get(t)) for t in a["topics"]
                                         if a["topics"].get(t) != b["topics"].get(t)}


def _files(bag: Path) -> dict[str, bytes]:
    return {f.name: f.read_bytes() for f in sorted(bag.iterdir())}


def test_bad_input_one_line_exit_2_nothing_lost(mission_run, tmp_path, capsys):
    bag = mission_run["bag"]
    assert mission_run["run"].returncode == 0
    before = _files(bag)
    other = tmp_path / "other.yaml"
    doc = yaml.safe_load(mission_run["cfg"].read_text())
    doc["/**"]["ros__parameters"]["orbit_cd_area_over_mass_m2_kg"] = 0.6
    other.write_text(yaml.safe_dump(doc))
    no_ck = tmp_path / "no_checkpoint"
    shutil.copytree(bag, no_ck)
    (no_ck / "mission_checkpoint.npz").unlink()
    cases = [
        (["--restart", "--record", str(tmp_path / "r")], "--restart", None),
        (["--resume", str(bag), "--config", str(other)], "orbit_cd_area_over_mass_m2_kg", bag),
        (["--resume", str(no_ck)], "no mission checkpoint", no_ck),
    ]
    from magsat_ros.cli.main import main

    for extra, words, kept in cases:
        argv = ["launch", "--composed", "--mission", "--domain", "0", "--script", str(mission_run["script"])]
        if "--config" not in extra:
            argv += ["--config", str(mission_run["cfg"])]
        code = main(argv + extra)                 # refused before any process starts
        lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
        assert code == 2 and len(lines) == 1 and words in lines[0], lines
        if kept is not None:
            assert not Path(str(kept) + ".interrupted").exists()
    assert _files(bag) == before
    assert not (tmp_path / "r").exists()


def test_mission_report_rebuilds_the_plants_environment(mission_run):
    from magsat_ros.paper.mission_report import mission_report

    assert mission_run["run"].returncode == 0
    rep = mission_report(mission_run["bag"], load_params(str(mission_run["cfg"])))
    # the report's environment rows are the plant's own: its density equals the one the plant recorded
    assert rep["density_rebuilt_max_rel_diff"] < 1e-9
    assert rep["days_analysed"] == 1
    assert [(c["topic"], c["value"]) for c in rep["commands"]][:1] == [("boom_length", 4.7)]
    assert len(rep["commands"]) == len(mission_run["cmds"])
