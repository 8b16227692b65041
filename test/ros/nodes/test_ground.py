"""Ground console parsing: every command is type- and range-checked against config/schema.yaml before it is
sent (the same limits the flight logic enforces), scripts are 'at <t> <command>' lines."""
from __future__ import annotations

import pytest

from magsat_ros.core.errors import CommandError
from magsat_ros.core.flight_logic import FlightLogic
from magsat_ros.core.params import load_params
from magsat_ros.ros.nodes.ground import Command, parse_command, parse_script

P = load_params()


@pytest.mark.parametrize("line, name, value", [
    ("boom 4.7", "boom_length_m", 4.7), ("pitch_bias -3.5", "pitch_bias_deg", -3.5),
    ("rollyaw_bound 1.5", "rollyaw_error_bound_deg", 1.5), ("dump_band 200", "dump_band_rpm", 200.0),
    ("coils off", "coils_enabled", False), ("coils on", "coils_enabled", True),
    ("mode pitch_only", "fsw_mode", "pitch_only"), ("BOOM 12", "boom_length_m", 12.0),
])
def test_valid_commands_parse_to_what_the_flight_logic_accepts(line, name, value):
    cmd = parse_command(line, P)
    assert (cmd.name, cmd.value) == (name, value)
    assert FlightLogic(P).apply_command(cmd.name, cmd.value)[0]       # the on-board check agrees


@pytest.mark.parametrize("line, fragment", [
    ("boom 12.5", "out of range"), ("boom -1", "out of range"), ("boom nan", "finite"), ("boom inf", "finite"),
    ("boom four", "expected a number"), ("pitch_bias 25", "out of range"), ("dump_band 5", "out of range"),
    ("coils maybe", "on or off"), ("mode sleep", "not one of"), ("warp 9", "unknown command"),
    ("boom", "expected one value"), ("run_until", "expected one sim time"), ("pause now", "takes no argument"),
])
def test_bad_commands_are_refused_with_a_reason_before_sending(line, fragment):
    with pytest.raises(CommandError, match=fragment):
        parse_command(line, P)
    name_val = line.split()
    # whatever the console refuses, the flight logic refuses too (when the command exists and is numeric)
    if name_val[0] == "boom" and len(name_val) == 2:
        try:
            v = float(name_val[1])
        except ValueError:
            return
        assert not FlightLogic(P).apply_command("boom_length_m", v)[0]


def test_script_lines_sorted_by_time_and_bad_lines_named():
    entries = parse_script("# a comment\nat 600 boom 6.0\n\nat 100 coils off  # trailing\n", P)
    assert entries == [(100.0, Command("coils", "coils_enabled", False)), (600.0, Command("boom", "boom_length_m", 6.0))]
    with pytest.raises(CommandError, match="script line 2"):
        parse_script("at 1 boom 5\nat x boom 5\n", P)
    with pytest.raises(CommandError, match="script line 1: boom"):
        parse_script("at 5 boom 99\n", P)
    with pytest.raises(CommandError, match="expected 'at <sim time s> <command>'"):
        parse_script("boom 5\n", P)
