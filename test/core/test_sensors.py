"""Sensor models against their definitions: Euler angles, inertial gyro, relative tach, noise statistics."""
from __future__ import annotations

import math

import numpy as np
import pytest

from magsat_ros.core import sensors as se
from magsat_ros.core.dynamics import IH, IW, NX
from magsat_ros.core.frames import dcm_312, dcm_ON, quat_from_dcm
from magsat_ros.core.params import load_params

R = np.array([6.9e6, 1.0e5, 2.0e5])
V = np.array([-50.0, 1000.0, 7500.0])


def _state(psi: float, phi: float, theta: float, w_y: float = -1.1e-3, h: float = 3.0) -> np.ndarray:
    x = np.zeros(NX)
    x[0:4] = quat_from_dcm(dcm_312(psi, phi, theta) @ dcm_ON(R, V))
    x[IW + 1] = w_y
    x[IH] = h
    return x


def _sp(**kw: object) -> np.ndarray:
    return se.sensor_vector(load_params().replace(**kw))


def test_ir_scanner_reads_312_roll_and_pitch_plus_bias() -> None:
    sp = _sp(ir_noise_deg=0.0, ir_quantization_deg=0.0, ir_roll_bias_deg=0.5, ir_pitch_bias_deg=-0.25)
    hold = np.zeros(se.NM)
    se.measure(_state(0.3, 0.05, -0.12), dcm_ON(R, V), np.zeros(3), sp, 0, hold)
    assert hold[se.M_ROLL] == pytest.approx(0.05 + math.radians(0.5), abs=1e-12)
    assert hold[se.M_PITCH] == pytest.approx(-0.12 - math.radians(0.25), abs=1e-12)


def test_quantization_rounds_to_step() -> None:
    sp = _sp(ir_noise_deg=0.0, ir_quantization_deg=0.1)
    hold = np.zeros(se.NM)
    se.measure(_state(0.0, math.radians(0.234), math.radians(-0.26)), dcm_ON(R, V), np.zeros(3), sp, 0, hold)
    assert math.degrees(hold[se.M_ROLL]) == pytest.approx(0.2, abs=1e-9)
    assert math.degrees(hold[se.M_PITCH]) == pytest.approx(-0.3, abs=1e-9)


def test_gyro_is_inertial_and_tach_is_relative_speed() -> None:
    sp = _sp(gyro_noise_deg_s=0.0, gyro_bias_deg_s=0.01, tach_quantization_rpm=0.0)
    hold = np.zeros(se.NM)
    x = _state(0.0, 0.0, 0.0, w_y=-1.13e-3, h=3.0)
    se.measure(x, dcm_ON(R, V), np.zeros(3), sp, 0, hold)
    assert hold[se.M_GYRO] == pytest.approx(-1.13e-3 + math.radians(0.01), abs=1e-15)
    jw = load_params()["wheel_inertia_kg_m2"]
    assert hold[se.M_TACH] == pytest.approx((3.0 / jw - 1.13e-3) * 60 / (2 * math.pi), rel=1e-14)


def test_noise_sigma_is_per_sample_sigma_over_sqrt_samples_per_period() -> None:
    """25 Hz scanner at a 1 s control period: the delivered roll is the mean of 25 samples, sigma/5.
    20000 draws: the sample std has relative standard error 1/sqrt(2 N) = 0.5 %; tolerance 3 %."""
    sp = _sp(ir_noise_deg=0.05, ir_quantization_deg=0.0, gyro_noise_deg_s=0.002)
    stream = se.NoiseStream(123)
    noise = stream.upto(20000)
    x = _state(0.0, 0.0, 0.0)
    c_on = dcm_ON(R, V)
    roll = np.empty(20000)
    gyro = np.empty(20000)
    hold = np.zeros(se.NM)
    for k in range(20000):
        se.measure(x, c_on, noise[k], sp, k, hold)
        roll[k], gyro[k] = hold[se.M_ROLL], hold[se.M_GYRO]
    assert np.std(roll) == pytest.approx(math.radians(0.05) / 5.0, rel=0.03)
    assert np.std(gyro) == pytest.approx(math.radians(0.002) / math.sqrt(10.0), rel=0.03)


def test_slow_sensor_holds_between_updates() -> None:
    """A 0.25 Hz gyro at a 1 s control period updates every 4th step and holds in between."""
    sp = _sp(gyro_update_rate_hz=0.25, gyro_noise_deg_s=0.01)
    noise = se.NoiseStream(5).upto(12)
    hold = np.zeros(se.NM)
    out = []
    for k in range(12):
        se.measure(_state(0.0, 0.0, 0.0), dcm_ON(R, V), noise[k], sp, k, hold)
        out.append(hold[se.M_GYRO])
    assert out[0] == out[1] == out[2] == out[3] != out[4] == out[5] == out[6] == out[7] != out[8]


def test_noise_stream_chunked_equals_whole() -> None:
    """Drawing chunk by chunk (Plant) gives exactly the numbers drawn at once (simulate)."""
    a = se.NoiseStream(42)
    whole = a.upto(3 * se.NOISE_CHUNK + 5)
    b = se.NoiseStream(42)
    parts = np.concatenate([b.chunk(i) for i in range(4)])[:3 * se.NOISE_CHUNK + 5]
    assert np.array_equal(whole, parts)
    assert np.array_equal(se.NoiseStream(42).upto(10), np.random.default_rng(42).standard_normal((10, 3)))


def test_noise_blocks_of_any_size_continue_the_same_stream() -> None:
    """simulate draws 4096-step blocks, Plant and the sensor nodes whole chunks: identical numbers."""
    a = se.NoiseStream(9)
    blocks = np.concatenate([a.next_rows(4096) for _ in range(5)] + [a.next_rows(7)])
    b = se.NoiseStream(9)
    chunks = np.concatenate([b.chunk(0), b.chunk(1)])[:blocks.shape[0]]
    assert np.array_equal(blocks, chunks)
