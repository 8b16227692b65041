"""The plant stepped one control period at a time (for the ROS plant node), and the shared building blocks
of the fused batch simulator: the packed environment table in fixed chunks, per-member vectors, and the
per-member step kernel.

Timing of one control step k (t_k = k * dt), the same in ``Plant`` and in ``simulate``:
1. sensors sample the state at t_k (noise row k of the member's stream);
2. the flight logic turns (measurements, ephemeris at t_k) into actuator commands;
3. the plant integrates t_k -> t_k+1 with those commands held (RK4, ``dynamics_substeps`` substeps).

Environment: ``core.environment.build_environment`` tabulated on a grid of half-substeps (RK4 needs t,
t + h/2, t + h), in chunks of ``CHUNK_STEPS`` control steps aligned to t = 0; chunk c holds
``2 * substeps * CHUNK_STEPS + 1`` rows. Both ``Plant`` and ``simulate`` read step k from chunk k // CHUNK_STEPS,
so they see the very same numbers, and a free-running plant builds chunks as it goes.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from ..core.dynamics import (E_B, E_R, E_V, IH, IL, IQ, IW, NA, NE, NKB, NWS, NX, RPM_PER_RAD_S,
                             delivered_dipole_B, mats_from_pv, orbit_frame_elems, panel_geometry, physics_vector,
                             rk4_into)
from ..core.errors import ParameterError
from ..core.faults import Fault, FaultSchedule, VectorFaults, parse_faults
from ..core.flight_logic import fsw_step_member
from ..core.frames import dcm_312, dcm_from_quat, dcm_ON, quat_from_dcm
from ..core.sensors import NM, NOISE_CHUNK, NoiseStream, measure_row, sensor_vector

__all__ = ["Plant", "CHUNK_STEPS", "EnvironmentChunks", "pack_environment", "initial_state",
           "member_step", "ephemeris_from_row", "SPECIAL_OVERRIDES"]

CHUNK_STEPS = NOISE_CHUNK          # control steps per environment chunk (and per noise chunk)
# member_overrides keys that are not config keys
SPECIAL_OVERRIDES = ("boom_length_cmd_m", "srp_scale", "wheel_speed_initial_rpm")


def pack_environment(env: Any) -> np.ndarray:
    """Environment NamedTuple (core.environment) -> (T, NE) float64 table, layout dynamics.ENV."""
    t = env.r_N_m.shape[0]
    out = np.zeros((t, NE))
    out[:, 0:3] = env.r_N_m
    out[:, 3:6] = env.v_N_m_s
    out[:, 6] = env.density_kg_m3
    out[:, 7] = env.lambda_kh
    out[:, 8:11] = env.omega_cross_r_N_m_s
    out[:, 11:14] = env.b_N_T
    out[:, 14:17] = env.sun_N_unit
    out[:, 17] = np.asarray(env.in_eclipse, dtype=float)
    out[:, 18] = env.arg_latitude_rad
    out[:, 19] = env.mean_motion_rad_s
    out[:, 20] = env.true_anomaly_rad
    return out


class EnvironmentChunks:
    """Lazily built, cached environment chunks (shared by all members of a run)."""

    def __init__(self, params: Any) -> None:
        self.params = params
        self.dt = float(params["control_period_s"])
        self.substeps = int(params["dynamics_substeps"])
        self.rows = 2 * self.substeps * CHUNK_STEPS + 1
        self._cache: dict[int, np.ndarray] = {}

    def times(self, c: int) -> np.ndarray:
        return (c * CHUNK_STEPS + np.arange(self.rows) / (2.0 * self.substeps)) * self.dt

    def chunk(self, c: int) -> np.ndarray:
        if c not in self._cache:
            from ..core.environment import build_environment, tabulation_reach_s
            from ..core.orbit import ReentryError

            t = self.times(c)
            try:
                rows = pack_environment(build_environment(self.params, t))
            except ReentryError as err:
                # rows after the last step a run can take before the reentry (``run_length``) are never stepped
                # through: NaN, so that any use of them would show
                ok = t <= err.event.t_s - tabulation_reach_s(self.params)
                if not ok.any():
                    raise
                head = pack_environment(build_environment(self.params, t[ok]))
                rows = np.full((t.size, head.shape[1]), np.nan)
                rows[:head.shape[0]] = head
            self._cache[c] = np.ascontiguousarray(rows)
        return self._cache[c]


    def drop_before(self, c: int) -> None:
        for k in [k for k in self._cache if k < c]:
            del self._cache[k]

def run_length(params: Any, n_steps: int) -> tuple[int, Any]:
    """Control steps a run of ``n_steps`` takes, and the ``core.orbit.Reentry`` that cuts it short (else None).

    With drag decay the orbit ends where the mean altitude reaches ``orbit_reentry_altitude_km``; the run ends at
    the last control step whose environment (including the tables' interpolation reach past it,
    ``core.environment.tabulation_reach_s``) lies before that instant."""
    from ..core.environment import tabulation_reach_s
    from ..core.orbit import reentry

    dt = float(params["control_period_s"])
    reach_s = tabulation_reach_s(params)
    event = reentry(params, n_steps * dt + reach_s)
    if event is None:
        return n_steps, None
    last = int(math.floor((event.t_s - reach_s) / dt))
    if last >= n_steps:
        return n_steps, None
    return max(last, 0), event



def initial_state(params: Any, wheel_speed_rpm: float | None = None, env_row: np.ndarray | None = None) -> np.ndarray:
    """State x (9,) at t = 0: attitude from initial_{yaw,roll,pitch}_deg vs O, rate of O, wheel at
    ``wheel_speed_rpm`` relative to the body (default wheel_speed_nominal_rpm). ``env_row``: the packed
    environment row at t = 0 (row 0 of chunk 0); built here if not given."""
    if env_row is None:
        env_row = EnvironmentChunks(params).chunk(0)[0]
    r, v = np.array(env_row[0:3]), np.array(env_row[3:6])
    d2r = math.pi / 180.0
    c_on = dcm_ON(r, v)
    c_bo = dcm_312(params["initial_yaw_deg"] * d2r, params["initial_roll_deg"] * d2r,
                   params["initial_pitch_deg"] * d2r)
    c_bn = c_bo @ c_on
    x = np.zeros(NX)
    x[IQ:IQ + 4] = quat_from_dcm(c_bn)
    # omega_ON = |h| / r^2 about +h = -y_O: body at rest in O
    h = np.cross(r, v)
    w_on_n = h / float(r @ r)
    x[IW:IW + 3] = c_bn @ w_on_n
    rpm = params["wheel_speed_nominal_rpm"] if wheel_speed_rpm is None else float(wheel_speed_rpm)
    omega_rel = rpm / RPM_PER_RAD_S
    x[IH] = params["wheel_inertia_kg_m2"] * (omega_rel - x[IW + 1])    # h = J_w (Omega_rel + a.omega)
    x[IL] = params["trim_boom_length_initial_m"]
    return x


@njit(cache=True, inline="always")
def ephemeris_from_row(row: np.ndarray, eph: np.ndarray) -> None:
    """On-board ephemeris [arg_latitude, orbit rate |h|/r^2, b_O (T)] from one environment row."""
    rx, ry, rz = row[E_R], row[E_R + 1], row[E_R + 2]
    vx, vy, vz = row[E_V], row[E_V + 1], row[E_V + 2]
    hx, hy, hz = ry * vz - rz * vy, rz * vx - rx * vz, rx * vy - ry * vx
    eph[0] = row[18]
    eph[1] = math.sqrt(hx * hx + hy * hy + hz * hz) / (rx * rx + ry * ry + rz * rz)
    o00, o01, o02, o10, o11, o12, o20, o21, o22 = orbit_frame_elems(row)
    bx, by, bz = row[E_B], row[E_B + 1], row[E_B + 2]
    eph[2] = o00 * bx + o01 * by + o02 * bz
    eph[3] = o10 * bx + o11 * by + o12 * bz
    eph[4] = o20 * bx + o21 * by + o22 * bz


@njit(cache=True, inline="always")
def member_step(x, rows, pv, mats, geom, sp, noise_row, k, hold, fst, fp, dt, substeps, eph, act, ws, kb):
    """One control step of one member (sense, logic, integrate); x, hold, fst, eph, act updated in place."""
    measure_row(x, rows[0], noise_row, sp, k, hold)
    ephemeris_from_row(rows[0], eph)
    fsw_step_member(hold, eph, fst, fp, act)
    rk4_into(x, rows, act, pv, mats, geom, dt, substeps, ws, kb)


class Plant:
    """One member's physics + sensors stepped one control period at a time (see module docstring).

    ``overrides``: per-member values as in ``simulate``'s member_overrides (scalars here).
    ``faults``: a ``core.faults.FaultSchedule`` (or list of entries), honoured exactly as ``simulate`` does
    (bit-identical); ``add_fault`` adds one at run time; ``fault_events`` lists every start/end so far
    (``pop_fault_events`` hands out the new ones). Uplink faults (command_loss/delay) concern the caller
    that delivers ground commands (``core.faults.filter_commands``).
    """

    def __init__(self, params: Any, seed: int = 0, overrides: dict[str, Any] | None = None,
                 faults: FaultSchedule | list | None = None) -> None:
        ov = dict(overrides or {})
        special = {k: ov.pop(k) for k in SPECIAL_OVERRIDES if k in ov}
        self.params = params.replace(**ov) if ov else params
        p = self.params
        self.dt = float(p["control_period_s"])
        self.substeps = int(p["dynamics_substeps"])
        self.env = EnvironmentChunks(p)
        self.pv = physics_vector(p, special.get("srp_scale"))
        self.mats = mats_from_pv(self.pv)
        self._ws = np.zeros(NWS)
        self._kb = np.zeros((NKB, NX))
        self.geom = panel_geometry(p)
        self.sp = sensor_vector(p)
        self.noise = NoiseStream(seed)
        self.x = initial_state(p, special.get("wheel_speed_initial_rpm"), self.env.chunk(0)[0])
        self.hold = np.zeros(NM)
        self.k = 0
        self._meas_k = -1
        self.boom_cmd_m = float(special.get("boom_length_cmd_m", p["trim_boom_length_initial_m"]))
        self.last_act = np.zeros(NA)
        self.last_act[4] = self.boom_cmd_m
        sched = faults if isinstance(faults, FaultSchedule) else parse_faults(list(faults or []))
        # 2-D views (batch of one) so the fault layer treats Plant and simulate alike
        self._pv2, self._sp2 = self.pv.reshape(1, -1), self.sp.reshape(1, -1)
        self._mats2 = self.mats.reshape((1,) + self.mats.shape)
        self._faults = VectorFaults(sched, self._pv2, self._sp2, self._mats2, self.dt)
        self._fault_next = self._faults.next_step
        self._events_out = 0

    # ---------------------------------------------------------------- faults
    @property
    def faults(self) -> FaultSchedule:
        return self._faults.schedule

    @property
    def fault_events(self) -> list[dict[str, Any]]:
        return list(self._faults.log)

    def pop_fault_events(self) -> list[dict[str, Any]]:
        """Fault start/end events since the previous call."""
        ev = self._faults.log[self._events_out:]
        self._events_out = len(self._faults.log)
        return list(ev)

    def add_fault(self, fault: Fault) -> None:
        """Schedule a fault at run time (a start in the past starts at the current step)."""
        if fault.at_s < self.time_s:
            end = None if fault.for_s is None else max(0.0, fault.at_s + fault.for_s - self.time_s)
            fault = Fault(fault.name, self.time_s, end, dict(fault.params), fault.label)
        self._faults.replace_schedule(self._faults.schedule.add(fault), self.k)
        self._fault_next = self._faults.next_step
        if self._meas_k == self.k and self._fault_next <= self.k:
            self._meas_k = -1           # not sampled with the new fault yet: sample again

    def update_faults(self) -> None:
        """Process the fault events due at the current step now (``measure``/``step`` do it anyway)."""
        if self._fault_next <= self.k:
            self._update_faults()

    def _update_faults(self) -> None:
        x2 = self.x.reshape(1, -1)
        self._faults.apply(self.k, x2, self._pv2, self._sp2, self._mats2)
        if not np.shares_memory(x2, self.x):
            self.x = x2.reshape(-1)
        self._fault_next = self._faults.next_step

    # ---------------------------------------------------------------- time and rows
    @property
    def time_s(self) -> float:
        return self.k * self.dt

    def _rows(self) -> np.ndarray:
        c, j = divmod(self.k, CHUNK_STEPS)
        if c > 0:
            self.env.drop_before(c)
        return self.env.chunk(c)[2 * self.substeps * j: 2 * self.substeps * (j + 1) + 1]

    # ---------------------------------------------------------------- API
    def measure(self) -> np.ndarray:
        """Sensor outputs at the current time [ir_roll_rad, ir_pitch_rad, gyro_rate_y_rad_s, tach_rpm]."""
        if self._fault_next <= self.k:
            self._update_faults()
        if self._meas_k != self.k:
            c, j = divmod(self.k, CHUNK_STEPS)
            noise_row = np.ascontiguousarray(self.noise.chunk(c)[j])
            if c > 0:
                self.noise.drop_before(c)
            measure_row(self.x, self._rows()[0], noise_row, self.sp, self.k, self.hold)
            self._meas_k = self.k
        return self.hold.copy()

    def ephemeris(self) -> np.ndarray:
        """On-board ephemeris [arg_latitude_rad, orbit_rate_rad_s, b_O_x, b_O_y, b_O_z (T)] now."""
        eph = np.zeros(5)
        ephemeris_from_row(self._rows()[0], eph)
        return eph

    def set_boom_command(self, length_m: float) -> None:
        """Boom length command used when the actuator vector carries none (4 entries or NaN)."""
        lmax = self.params["trim_boom_length_max_m"]
        if not 0.0 <= float(length_m) <= lmax:
            raise ParameterError(f"boom length command: {length_m!r} m is out of range [0.0, {lmax}]")
        self.boom_cmd_m = float(length_m)

    def step(self, actuator_cmds: np.ndarray) -> None:
        """Integrate one control period with [wheel_torque_Nm, m_x, m_y, m_z (A m^2)(, boom_length_cmd_m)]."""
        self.measure()                              # sensors sample at t_k even if nobody asked
        a = np.asarray(actuator_cmds, dtype=float).ravel()
        if a.size < 4 or not np.all(np.isfinite(a[:4])):
            raise ParameterError(f"actuator command: expected finite [wheel_torque_Nm, m_x, m_y, m_z(, boom_m)], got {a!r}")
        act = np.zeros(NA)
        act[:min(NA, a.size)] = a[:NA]
        if a.size < NA or not math.isfinite(act[4]):
            act[4] = self.boom_cmd_m
        else:
            self.boom_cmd_m = float(act[4])
        self.last_act = act
        rk4_into(self.x, self._rows(), act, self.pv, self.mats, self.geom, self.dt, self.substeps, self._ws, self._kb)
        self.k += 1

    def truth(self) -> dict[str, Any]:
        """True state now: q_BN, omega_BN_B, wheel, boom, Euler angles vs O, RA/Dec of the pitch axis vs NON."""
        from ..core.frames import euler312_from_dcm, pitch_axis_ra_dec_rel_non

        row = self._rows()[0]
        r, v = row[0:3].copy(), row[3:6].copy()
        c_bn = dcm_from_quat(self.x[IQ:IQ + 4].copy())
        psi, phi, theta = euler312_from_dcm(c_bn @ dcm_ON(r, v).T)
        a, d = pitch_axis_ra_dec_rel_non(c_bn, r, v)
        jw = self.params["wheel_inertia_kg_m2"]
        return {
            "t_s": self.time_s, "q_BN": self.x[IQ:IQ + 4].copy(), "omega_BN_B_rad_s": self.x[IW:IW + 3].copy(),
            "h_wheel_Nms": float(self.x[IH]), "boom_length_m": float(self.x[IL]),
            "wheel_speed_rpm": float((self.x[IH] / jw + self.x[IW + 1]) * RPM_PER_RAD_S),
            "euler_BO_rad": np.array([psi, phi, theta]), "ra_rel_non_rad": a, "dec_rel_non_rad": d,
            "coil_dipole_A_m2": delivered_dipole_B(self.last_act[1:4].copy(), self.pv),
        }

    def environment(self) -> dict[str, Any]:
        """Environment at the current time (the packed row, by name)."""
        row = self._rows()[0]
        return {"t_s": self.time_s, "r_N_m": row[0:3].copy(), "v_N_m_s": row[3:6].copy(),
                "density_kg_m3": float(row[6] * self.pv[31]), "lambda_kh": float(row[7]),
                "omega_cross_r_N_m_s": row[8:11].copy(), "b_N_T": row[11:14].copy(),
                "sun_N_unit": row[14:17].copy(), "in_eclipse": bool(row[17] > 0.5),
                "arg_latitude_rad": float(row[18]), "mean_motion_rad_s": float(row[19]),
                "true_anomaly_rad": float(row[20])}
