"""Bad ground commands: property-based fuzzing with hypothesis.

- ``FlightLogic.apply_command``: >= 10,000 inputs (NaN, inf, out of range, wrong type, unknown command) give no
  crash; a rejection carries a reason and leaves the flight-logic state bit for bit unchanged; an acceptance
  holds a value that config/schema.yaml (read here with yaml, independently of the core's validator) allows,
  and changes exactly the commanded state entry.
- The ground console's parser (``magsat_ros.ros.nodes.ground.parse_command`` / ``parse_script``): >= 10,000
  malformed lines and scripts give either a CommandError (one line) or a command the flight logic accepts.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from magsat_ros.core.errors import CommandError
from magsat_ros.core.flight_logic import COMMANDS, FlightLogic
from magsat_ros.core.params import load_params

BUDGET = 10_000                     # at least 10,000 fuzzed inputs per entry point
FUZZ = settings(max_examples=BUDGET, deadline=None, database=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
SCHEMA = yaml.safe_load((Path(__file__).resolve().parents[3] / "config" / "schema.yaml").read_text())["parameters"]
PARAMS = load_params()
# command -> the schema key holding its valid range (the boom's range is capped by the boom's length)
RANGE_KEY = {"boom_length_m": "trim_boom_length_initial_m", "pitch_bias_deg": "pitch_bias_deg",
             "rollyaw_error_bound_deg": "rollyaw_error_bound_deg", "dump_band_rpm": "dump_band_rpm"}
FLOAT_MAX_INT = 2 ** 1000           # integers float() can convert (larger ones: test_huge_integer_command_is_rejected_not_raised)


def _real(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def allowed(name: Any, value: Any) -> bool:
    """Independent truth: is (name, value) a valid ground command according to the schema?"""
    if name not in COMMANDS:
        return False
    if name in RANGE_KEY:
        lo, hi = SCHEMA[RANGE_KEY[name]]["range"]
        if name == "boom_length_m":
            hi = min(hi, PARAMS["trim_boom_length_max_m"])
        return _real(value) and math.isfinite(float(value)) and lo <= float(value) <= hi
    if name == "coils_enabled":
        return isinstance(value, bool)
    return isinstance(value, str) and value in SCHEMA["fsw_mode"]["choices"]


def _ranges_near_limits() -> st.SearchStrategy[float]:
    """Values around every command's limits (inside, on and just outside), to reach both verdicts often."""
    edges = sorted({float(x) for k in RANGE_KEY.values() for x in SCHEMA[k]["range"]})
    return st.one_of(st.sampled_from(edges),
                     st.floats(min_value=-400.0, max_value=6000.0),
                     st.sampled_from(edges).map(lambda e: math.nextafter(e, math.inf)),
                     st.sampled_from(edges).map(lambda e: math.nextafter(e, -math.inf)))


NAMES = st.one_of(st.sampled_from(COMMANDS), st.sampled_from(COMMANDS).map(str.upper), st.text(max_size=20),
                  st.none(), st.integers(), st.sampled_from(["boom", "mode", "pitch_bias_deg ", ""]))
VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), _ranges_near_limits(),
    st.integers(min_value=-FLOAT_MAX_INT, max_value=FLOAT_MAX_INT), st.integers(min_value=-20, max_value=6000),
    st.booleans(), st.none(), st.text(max_size=12), st.sampled_from(["mission", "pitch_only", "standby", "MISSION",
                                                                     "nan", "inf", "1.0", "on"]),
    st.binary(max_size=8), st.complex_numbers(), st.lists(st.floats(), max_size=3),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
    st.floats(allow_nan=True).map(np.float64), st.integers(-100, 100).map(np.int64),
    st.tuples(st.floats(), st.floats()))


PAIRS = st.one_of(
    st.tuples(NAMES, VALUES),
    st.tuples(st.sampled_from(sorted(RANGE_KEY)), _ranges_near_limits()),
    st.tuples(st.just("coils_enabled"), st.one_of(st.booleans(), st.integers(0, 1), st.sampled_from(["on", "off"]))),
    st.tuples(st.just("fsw_mode"), st.one_of(st.sampled_from(SCHEMA["fsw_mode"]["choices"]), st.text(max_size=10))))


def test_flight_logic_survives_10000_bad_commands() -> None:
    fl = FlightLogic(PARAMS, batch=2)
    calls = {"n": 0, "accepted": 0}

    @FUZZ
    @given(pair=PAIRS)
    def prop(pair: tuple[Any, Any]) -> None:
        name, value = pair
        calls["n"] += 1
        state0, fp0 = fl.state.copy(), fl.fp.copy()
        accepted, reason = fl.apply_command(name, value)        # must not raise
        assert isinstance(accepted, bool) and isinstance(reason, str) and reason.strip() and "\n" not in reason
        assert accepted == allowed(name, value), (name, value, reason)
        assert np.array_equal(fl.fp, fp0)
        if not accepted:
            assert np.array_equal(fl.state, state0, equal_nan=True), (name, value)
        else:
            calls["accepted"] += 1
            changed = np.nonzero(np.any(fl.state != state0, axis=0))[0]
            assert changed.size <= 1                              # only the commanded entry moves
            fl.state[:] = state0

    prop()
    assert calls["n"] >= BUDGET
    assert BUDGET // 20 < calls["accepted"] < calls["n"] - BUDGET // 20   # both verdicts exercised


def test_huge_integer_command_is_rejected_not_raised() -> None:
    ok, reason = FlightLogic(PARAMS).apply_command("pitch_bias_deg", 10 ** 400)
    assert not ok and reason


@pytest.mark.parametrize("member", [2, -1, 1.0, True, "1"])
def test_command_to_a_member_outside_the_batch_is_rejected_and_changes_nothing(member: Any) -> None:
    fl = FlightLogic(PARAMS, batch=2)
    state0 = fl.state.copy()
    ok, reason = fl.apply_command("pitch_bias_deg", 1.0, member=member)
    assert not ok and "valid: 0 .. 1" in reason and repr(member) in reason
    assert np.array_equal(fl.state, state0) and fl.last_command == [None, None]
    ok, _ = fl.apply_command("pitch_bias_deg", 1.0, member=1)      # the last valid member is accepted
    assert ok and fl.state[1].tolist() != state0[1].tolist() and fl.state[0].tolist() == state0[0].tolist()


# ---------------------------------------------------------------- ground console parser
ground = pytest.importorskip("magsat_ros.ros.nodes.ground")

NUMBER_TEXT = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.integers().map(str),
                        st.sampled_from(["nan", "-inf", "+inf", "1e400", "-0", "0x10", "1_0", "", "4.7m", "1,5"]),
                        st.text(max_size=8))
WORD = st.one_of(st.sampled_from(sorted(ground.WORDS) + sorted(ground.CONTROL_WORDS)),
                 st.sampled_from(sorted(ground.WORDS)).map(str.upper), st.text(min_size=1, max_size=10))
LINE = st.one_of(
    st.builds(lambda w, args: " ".join([w, *args]), WORD, st.lists(NUMBER_TEXT, max_size=3)),
    st.builds(lambda w, a, c: f"{w} {a} #{c}", WORD, NUMBER_TEXT, st.text(max_size=6)),
    st.text(max_size=40))


_FL = FlightLogic(PARAMS)


def _check_parsed(cmd: Any) -> None:
    """A parsed command is a console word; a flight-logic command is one the flight logic accepts."""
    assert cmd.word in ground.WORDS or cmd.word in ground.CONTROL_WORDS
    if cmd.word in ground.WORDS:
        assert allowed(cmd.name, cmd.value), cmd
        state0 = _FL.state.copy()
        assert _FL.apply_command(cmd.name, cmd.value)[0], cmd
        _FL.state[:] = state0
    elif cmd.word == "run_until":
        assert math.isfinite(cmd.value) and cmd.value >= 0


def test_console_parser_survives_10000_malformed_lines() -> None:
    calls = {"n": 0, "parsed": 0}

    @FUZZ
    @given(line=LINE)
    def prop(line: str) -> None:
        calls["n"] += 1
        try:
            cmd = ground.parse_command(line, PARAMS)
        except CommandError as exc:
            assert str(exc).strip() and "\n" not in str(exc)
            return
        if cmd is not None:
            calls["parsed"] += 1
            _check_parsed(cmd)

    prop()
    assert calls["n"] >= BUDGET and calls["parsed"] > BUDGET // 100


def test_console_script_parser_survives_10000_malformed_scripts() -> None:
    time_text = st.one_of(NUMBER_TEXT, st.floats(min_value=0, max_value=1e6).map(repr))
    script_line = st.one_of(st.builds(lambda t, c: f"at {t} {c}", time_text, LINE),
                            st.builds(lambda a, t, c: f"{a} {t} {c}", st.sampled_from(["AT", "at", "@", ""]),
                                      time_text, LINE), LINE)
    calls = {"n": 0, "lines": 0}

    # half the budget in scripts of 1-4 lines: >= BUDGET lines through parse_script
    @settings(FUZZ, max_examples=BUDGET // 2)
    @given(lines=st.lists(script_line, min_size=1, max_size=4))
    def prop(lines: list[str]) -> None:
        calls["n"] += 1
        calls["lines"] += len(lines)
        try:
            entries = ground.parse_script("\n".join(lines), PARAMS)
        except CommandError as exc:
            msg = str(exc)
            assert msg.startswith("script line ") and "\n" not in msg
            return
        times = [t for t, _ in entries]
        assert times == sorted(times) and all(math.isfinite(t) and t >= 0 for t in times)
        for _, cmd in entries:
            _check_parsed(cmd)

    prop()
    assert calls["lines"] >= BUDGET
