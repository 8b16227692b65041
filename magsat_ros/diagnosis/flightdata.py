"""Flight data as the diagnoser sees it, and its documented CSV form.

``FlightData`` holds what a spacecraft's telemetry and ground records give: the definitive attitude (star-camera
solution) as ``q_BN`` samples, the wheel tachometer, the coil on/off flags, the trim-boom length and the ground
command history, all on times in seconds since ``epoch``. It is read from a bag (``bagio.read_flight_bag``, which
goes through ``magsat_ros.bag.load_bag``) or from CSV (this module).

CSV form (for flight data from elsewhere), one file, comma separated, ``#`` lines are metadata:

    # epoch_utc: 1979-10-30T14:16:00
    # command: <t_s>,<name>,<value>          (zero or more; names as the flight logic's ground commands)
    t_s,q_x,q_y,q_z,q_w,wheel_speed_rpm,coil_x,coil_y,coil_z,boom_length_m
    0.0,0.0012,...

``q_*`` is the definitive attitude quaternion q_BN (scalar last, docs/INTERFACES.md), ``coil_*`` the commanded
coil dipoles in A m^2 (0 = off; on/off flags 0/1 work as well). Optional columns ``ir_roll_rad, ir_pitch_rad,
gyro_rate_y_rad_s`` carry the downlinked sensor outputs (IR scanner roll/pitch, pitch-gyro rate).
A missing value is an empty field (a gap).
"""
from __future__ import annotations

import csv
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import MagsatError
from ..core.params import parse_utc

__all__ = ["FlightData", "read_flight_csv", "write_flight_csv", "CSV_COLUMNS", "FlightDataError"]

CSV_COLUMNS = ("t_s", "q_x", "q_y", "q_z", "q_w", "wheel_speed_rpm", "coil_x", "coil_y", "coil_z", "boom_length_m")
#: optional columns: the downlinked sensor outputs (empty field = no sample)
CSV_SENSOR_COLUMNS = ("ir_roll_rad", "ir_pitch_rad", "gyro_rate_y_rad_s")


class FlightDataError(MagsatError):
    """Flight data missing, malformed or inconsistent."""


@dataclass
class FlightData:
    epoch: datetime
    t_s: np.ndarray                    # (N,) definitive-attitude times, s since epoch
    q_BN: np.ndarray                   # (N, 4) definitive attitude, scalar last
    tach_t_s: np.ndarray
    wheel_speed_rpm: np.ndarray
    coil_t_s: np.ndarray
    coil_on: np.ndarray                # (M, 3) commanded coil dipole per body axis, A m^2 (non-zero = firing)
    boom_t_s: np.ndarray
    boom_length_m: np.ndarray
    commands: list[tuple[float, str, Any]] = field(default_factory=list)
    source: str = ""
    #: the flight logic's own sensor outputs, downlinked (empty when the data have none): IR scanner roll and
    #: pitch (rad, 3-1-2 angles of B in O as sensed, with the scanner's noise, bias, quantization) and the pitch
    #: gyro's inertial rate omega_BN_B y (rad/s, with its noise and bias)
    ir_t_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ir_roll_pitch_rad: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    gyro_t_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    gyro_rate_rad_s: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def has_sensor_telemetry(self) -> bool:
        return self.ir_t_s.size > 0 or self.gyro_t_s.size > 0

    @property
    def t_end_s(self) -> float:
        return float(self.t_s[-1]) if self.t_s.size else 0.0

    def boom_at(self, t_s: float) -> float:
        if self.boom_t_s.size == 0:
            return float("nan")
        i = int(np.clip(np.searchsorted(self.boom_t_s, t_s, side="right") - 1, 0, self.boom_t_s.size - 1))
        return float(self.boom_length_m[i])

    def wheel_at(self, t_s: float, window_s: float = 60.0) -> float:
        sel = (self.tach_t_s >= t_s) & (self.tach_t_s < t_s + window_s) & np.isfinite(self.wheel_speed_rpm)
        if not np.any(sel):
            i = int(np.clip(np.searchsorted(self.tach_t_s, t_s), 0, max(self.tach_t_s.size - 1, 0)))
            return float(self.wheel_speed_rpm[i]) if self.tach_t_s.size else float("nan")
        return float(np.mean(self.wheel_speed_rpm[sel]))

    def check(self) -> None:
        if self.t_s.size < 10:
            raise FlightDataError(f"{self.source}: only {self.t_s.size} definitive-attitude samples (need >= 10)")
        if np.any(np.diff(self.t_s) <= 0):
            raise FlightDataError(f"{self.source}: definitive-attitude times are not increasing")
        n = np.linalg.norm(self.q_BN, axis=1)
        if np.any(np.abs(n[np.isfinite(n)] - 1.0) > 1e-3):
            raise FlightDataError(f"{self.source}: definitive attitude quaternions are not unit (|q| - 1 > 1e-3)")


def write_flight_csv(fd: FlightData, path: str | Path) -> None:
    """Write the CSV form (all series resampled onto the definitive-attitude times, nearest earlier sample)."""
    def at(t_src: np.ndarray, x: np.ndarray) -> np.ndarray:
        if t_src.size == 0:
            return np.full((fd.t_s.size,) + x.shape[1:], np.nan)
        i = np.clip(np.searchsorted(t_src, fd.t_s, side="right") - 1, 0, t_src.size - 1)
        return x[i]
    wheel = at(fd.tach_t_s, fd.wheel_speed_rpm)
    coil = at(fd.coil_t_s, fd.coil_on.astype(float))
    boom = at(fd.boom_t_s, fd.boom_length_m)
    sens = fd.has_sensor_telemetry
    if sens:
        ir = _exact_at(fd.ir_t_s, fd.ir_roll_pitch_rad, fd.t_s)
        gy = _exact_at(fd.gyro_t_s, fd.gyro_rate_rad_s, fd.t_s)
    with open(path, "w", newline="", encoding="utf-8") as f:
        f.write(f"# epoch_utc: {fd.epoch.strftime('%Y-%m-%dT%H:%M:%S.%f')}\n")
        for t, name, value in fd.commands:
            f.write(f"# command: {t!r},{name},{value}\n")
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS + (CSV_SENSOR_COLUMNS if sens else ()))
        for k in range(fd.t_s.size):
            row = [repr(float(fd.t_s[k]))] + [repr(float(v)) for v in fd.q_BN[k]] + \
                [repr(float(wheel[k]))] + [repr(float(c)) for c in coil[k]] + [repr(float(boom[k]))]
            if sens:
                row += ["" if not np.isfinite(v) else repr(float(v)) for v in (ir[k, 0], ir[k, 1], gy[k])]
            w.writerow(row)


def _exact_at(t_src: np.ndarray, x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """x at the times t where t_src has a sample within 1 ms (NaN elsewhere)."""
    out = np.full((t.size,) + x.shape[1:], np.nan)
    if t_src.size == 0:
        return out
    i = np.clip(np.searchsorted(t_src, t), 0, t_src.size - 1)
    j = np.clip(i - 1, 0, t_src.size - 1)
    k = np.where(np.abs(t_src[j] - t) < np.abs(t_src[i] - t), j, i)
    ok = np.abs(t_src[k] - t) < 1e-3
    out[ok] = x[k[ok]]
    return out


def read_flight_csv(path: str | Path) -> FlightData:
    """Read the CSV form documented in the module docstring."""
    p = Path(path)
    epoch = None
    commands: list[tuple[float, str, Any]] = []
    rows: list[list[str]] = []
    header: list[str] | None = None
    try:
        with open(p, encoding="utf-8") as f:
            for line in f:
                s = line.strip()
                if not s:
                    continue
                if s.startswith("#"):
                    body = s[1:].strip()
                    if body.startswith("epoch_utc:"):
                        epoch = parse_utc(body.split(":", 1)[1].strip())
                    elif body.startswith("command:"):
                        t, name, value = body.split(":", 1)[1].strip().split(",", 2)
                        commands.append((float(t), name.strip(), _value(value.strip())))
                    continue
                cells = next(csv.reader([s]))
                if header is None:
                    header = [c.strip() for c in cells]
                    continue
                rows.append(cells)
    except FileNotFoundError:
        raise FlightDataError(f"{p}: no such flight-data file") from None
    except ValueError as exc:
        raise FlightDataError(f"{p}: malformed metadata line ({exc})") from None
    if epoch is None:
        raise FlightDataError(f"{p}: missing '# epoch_utc: <ISO-8601 UTC>' line")
    if header is None or any(c not in header for c in CSV_COLUMNS):
        raise FlightDataError(f"{p}: header must name the columns {', '.join(CSV_COLUMNS)}")
    col = {c: header.index(c) for c in CSV_COLUMNS}

    def num(cells: list[str], c: str) -> float:
        v = cells[col[c]].strip() if col[c] < len(cells) else ""
        return float(v) if v else float("nan")
    try:
        data = np.array([[num(r, c) for c in CSV_COLUMNS] for r in rows], dtype=float)
    except ValueError as exc:
        raise FlightDataError(f"{p}: non-numeric value ({exc})") from None
    t = data[:, 0]
    okq = np.all(np.isfinite(data[:, 1:5]), axis=1)
    okw = np.isfinite(data[:, 5])
    okc = np.all(np.isfinite(data[:, 6:9]), axis=1)
    okb = np.isfinite(data[:, 9])
    fd = FlightData(epoch, t[okq], data[okq, 1:5], t[okw], data[okw, 5], t[okc], data[okc, 6:9],
                    t[okb], data[okb, 9], sorted(commands, key=lambda c: c[0]), str(p))
    if all(c in header for c in CSV_SENSOR_COLUMNS):
        try:
            sd = np.array([[num2(r, header.index(c)) for c in CSV_SENSOR_COLUMNS] for r in rows], dtype=float)
        except ValueError as exc:
            raise FlightDataError(f"{p}: non-numeric sensor value ({exc})") from None
        oki = np.all(np.isfinite(sd[:, :2]), axis=1)
        okg = np.isfinite(sd[:, 2])
        fd.ir_t_s, fd.ir_roll_pitch_rad = t[oki], sd[oki, :2]
        fd.gyro_t_s, fd.gyro_rate_rad_s = t[okg], sd[okg, 2]
    fd.check()
    return fd


def num2(cells: list[str], i: int) -> float:
    v = cells[i].strip() if i < len(cells) else ""
    return float(v) if v else float("nan")


def _value(text: str) -> Any:
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        return float(text)
    except ValueError:
        return text
