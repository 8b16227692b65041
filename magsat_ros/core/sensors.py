"""Attitude sensors: IR horizon scanner (roll, pitch), pitch-rate gyro, wheel tachometer. Seeded noise.

Measurement vector per member (layout ``M_*``): ``[ir_roll_rad, ir_pitch_rad, gyro_rate_y_rad_s, tach_rpm]``.

- IR scanner: roll phi and pitch theta of B against the local horizon = the 3-1-2 Euler angles of ``dcm_BO``
  (frames.py), plus bias, Gaussian noise and quantization. Yaw is not sensed (ref sheet: yaw neither measured
  nor controlled).
- Pitch gyro: a rate gyro measures the INERTIAL rate of its case, so it reads ``omega_BN_B[1]`` (+ bias +
  noise). Held at rest in the orbit frame it reads -orbit rate (y_O = -h/|h|); the flight logic adds the
  ephemeris orbit rate to get the pitch rate relative to O.
- Tachometer: wheel speed relative to the body, ``Omega_rel = h / J_w + omega_y`` (dynamics.py), in rpm,
  quantized.
- Update rates: each sensor samples at its rate; with ``n = rate * control_period`` >= 1 samples per control
  period the value delivered at the control instant is their mean (noise sigma / sqrt(floor(n)); the attitude
  change within a period is neglected); with n < 1 the last sample is held for round(1 / n) control steps.

Noise streams: every member has its own ``numpy.random.default_rng(seed)`` and draws standard normals,
three per control step (IR roll, IR pitch, gyro), in order. ``Plant`` and the sensor nodes take them in chunks of
``NOISE_CHUNK`` steps (``NoiseStream.chunk``), the batch simulator in smaller blocks (``next_rows``); since the
generator draws one normal after another, both see the same numbers, so a batch member equals a single run
with the same seed.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from .dynamics import IH, IW, RPM_PER_RAD_S, _dcm_elems, orbit_frame_elems

__all__ = ["M_ROLL", "M_PITCH", "M_GYRO", "M_TACH", "NM", "NOISE_CHUNK", "NSP", "sensor_vector",
           "NoiseStream", "measure", "measure_row", "quantize"]

M_ROLL, M_PITCH, M_GYRO, M_TACH = 0, 1, 2, 3
NM = 4
NOISE_CHUNK = 16384
# sensor parameter vector layout
S_IRSIG, S_ROLLB, S_PITCHB, S_IRQ, S_IRHOLD, S_GSIG, S_GB, S_GHOLD, S_TQ, S_JW = range(10)
# fault injection (core/faults.py; all 0 when no fault is active): gyro bias drift (rad/s per control step)
# from step S_GK0; IR interference spike of peak (S_SPKR, S_SPKP) rad over S_SPKN steps from step S_SPK0 with
# shape S_SPKSH (0 square, 1 triangle, 2 half sine); S_DROP dropout bit mask (1 IR, 2 gyro, 4 tach) -> NaN
S_GDR, S_GK0, S_SPKR, S_SPKP, S_SPK0, S_SPKN, S_SPKSH, S_DROP = range(10, 18)
NSP = 18


def sensor_vector(params: Any) -> np.ndarray:
    """Pack one member's sensor parameters (a Params) into a float64 vector (layout ``S_*``)."""
    dt = params["control_period_s"]
    sp = np.zeros(NSP)
    d2r = math.pi / 180.0
    n_ir = params["ir_update_rate_hz"] * dt
    n_g = params["gyro_update_rate_hz"] * dt
    sp[S_IRSIG] = params["ir_noise_deg"] * d2r / math.sqrt(max(1.0, math.floor(n_ir + 1e-9)))
    sp[S_ROLLB] = params["ir_roll_bias_deg"] * d2r
    sp[S_PITCHB] = params["ir_pitch_bias_deg"] * d2r
    sp[S_IRQ] = params["ir_quantization_deg"] * d2r
    sp[S_IRHOLD] = 1.0 if n_ir >= 1.0 else float(max(1, round(1.0 / n_ir)))
    sp[S_GSIG] = params["gyro_noise_deg_s"] * d2r / math.sqrt(max(1.0, math.floor(n_g + 1e-9)))
    sp[S_GB] = params["gyro_bias_deg_s"] * d2r
    sp[S_GHOLD] = 1.0 if n_g >= 1.0 else float(max(1, round(1.0 / n_g)))
    sp[S_TQ] = params["tach_quantization_rpm"]
    sp[S_JW] = params["wheel_inertia_kg_m2"]
    return sp


class NoiseStream:
    """Standard-normal sensor noise for one member, drawn in fixed chunks from default_rng(seed)."""

    def __init__(self, seed: int) -> None:
        self.seed = int(seed)
        self._rng = np.random.default_rng(self.seed)
        self._chunks: list[np.ndarray] = []

    def upto(self, n_steps: int) -> np.ndarray:
        """Noise rows for control steps 0 .. n_steps-1, shape (n_steps, 3)."""
        while len(self._chunks) * NOISE_CHUNK < n_steps:
            self._chunks.append(self._rng.standard_normal((NOISE_CHUNK, 3)))
        return np.concatenate(self._chunks)[:n_steps] if self._chunks else np.zeros((0, 3))

    def chunk(self, index: int) -> np.ndarray:
        """Chunk number ``index`` (rows index*NOISE_CHUNK ...), drawing earlier chunks as needed."""
        while len(self._chunks) <= index:
            self._chunks.append(self._rng.standard_normal((NOISE_CHUNK, 3)))
        return self._chunks[index]

    def next_rows(self, n: int) -> np.ndarray:
        """The next n rows of the stream, shape (n, 3), continuing from the previous ``next_rows`` call.

        The generator's normals are drawn one after another, so blocks of any size concatenate to exactly the
        rows ``chunk`` gives (tested); do not mix the two on one stream."""
        return self._rng.standard_normal((n, 3))

    def drop_before(self, index: int) -> None:
        """Forget chunks below ``index`` (memory for free-running plants); they cannot be asked again."""
        for k in range(min(index, len(self._chunks))):
            self._chunks[k] = np.empty((0, 3))


@njit(cache=True)
def quantize(v: float, step: float) -> float:
    """Round v to the nearest multiple of step (no quantization when step <= 0)."""
    if step <= 0.0:
        return v
    return step * math.floor(v / step + 0.5)


@njit(cache=True, inline="always")
def _spike_shape(u: float, shape: float) -> float:
    """Unit spike profile at phase u in [0, 1) of the interference window: square, triangle, half sine."""
    if u < 0.0 or u >= 1.0:
        return 0.0
    if shape < 0.5:
        return 1.0
    if shape < 1.5:
        return 1.0 - abs(2.0 * u - 1.0)
    return math.sin(math.pi * u)


@njit(cache=True, inline="always")
def _measure_core(x: np.ndarray, o: tuple, noise: np.ndarray, sp: np.ndarray, k: int, hold: np.ndarray) -> None:
    if k % int(sp[S_IRHOLD]) == 0:
        c00, c01, c02, c10, c11, c12, c20, c21, c22 = _dcm_elems(x)
        o00, o01, o02, o10, o11, o12, o20, o21, o22 = o
        b12 = c10 * o20 + c11 * o21 + c12 * o22          # dcm_BO = dcm_BN dcm_ON^T, 3-1-2 phi and theta
        b02 = c00 * o20 + c01 * o21 + c02 * o22
        b22 = c20 * o20 + c21 * o21 + c22 * o22
        phi = math.asin(min(1.0, max(-1.0, b12)))
        theta = math.atan2(-b02, b22)
        if sp[S_SPKN] > 0.0:
            f = _spike_shape((k - sp[S_SPK0]) / sp[S_SPKN], sp[S_SPKSH])
            phi = phi + sp[S_SPKR] * f
            theta = theta + sp[S_SPKP] * f
        hold[M_ROLL] = quantize(phi + sp[S_ROLLB] + sp[S_IRSIG] * noise[0], sp[S_IRQ])
        hold[M_PITCH] = quantize(theta + sp[S_PITCHB] + sp[S_IRSIG] * noise[1], sp[S_IRQ])
    if k % int(sp[S_GHOLD]) == 0:
        hold[M_GYRO] = x[IW + 1] + sp[S_GB] + sp[S_GSIG] * noise[2]
        if sp[S_GDR] != 0.0:
            hold[M_GYRO] += sp[S_GDR] * (k - sp[S_GK0])
    omega_rel = x[IH] / sp[S_JW] + x[IW + 1]
    hold[M_TACH] = quantize(omega_rel * RPM_PER_RAD_S, sp[S_TQ])
    if sp[S_DROP] != 0.0:
        bits = int(sp[S_DROP])
        if bits & 1:
            hold[M_ROLL] = math.nan
            hold[M_PITCH] = math.nan
        if bits & 2:
            hold[M_GYRO] = math.nan
        if bits & 4:
            hold[M_TACH] = math.nan


@njit(cache=True)
def measure(x: np.ndarray, c_on: np.ndarray, noise: np.ndarray, sp: np.ndarray, k: int,
            hold: np.ndarray) -> None:
    """Sensor outputs at control step k for state x; updates ``hold`` (NM,) in place (it is the output).

    ``c_on`` is dcm_ON at this instant; ``noise`` the member's three standard normals for step k.
    """
    o = (c_on[0, 0], c_on[0, 1], c_on[0, 2], c_on[1, 0], c_on[1, 1], c_on[1, 2], c_on[2, 0], c_on[2, 1], c_on[2, 2])
    _measure_core(x, o, noise, sp, k, hold)


@njit(cache=True, inline="always")
def measure_row(x: np.ndarray, env_row: np.ndarray, noise: np.ndarray, sp: np.ndarray, k: int,
                hold: np.ndarray) -> None:
    """``measure`` with the orbit frame taken from a packed environment row (the simulator's path)."""
    _measure_core(x, orbit_frame_elems(env_row), noise, sp, k, hold)
