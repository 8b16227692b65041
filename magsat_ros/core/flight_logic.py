"""On-board flight logic: pitch loop, automatic momentum dump, roll-yaw coil correction, ground commands.

One plain class, ``FlightLogic``, batched (state arrays with a leading batch axis); the per-step math is the
numba kernel ``fsw_step_member`` shared with the fused headless simulator, so the same code runs headless
and, with batch 1, inside the ROS fsw node.

Inputs per control step (per member):
- measurements ``[ir_roll_rad, ir_pitch_rad, gyro_rate_y_rad_s, tach_rpm]`` (sensors.py);
- on-board ephemeris ``[arg_latitude_rad, orbit_rate_rad_s, b_O_x, b_O_y, b_O_z (T)]``: Magsat had no
  attitude magnetometer for control, so the logic takes its field knowledge from the ephemeris model field
  (the environment table) expressed in the orbit frame, rotated into the body by the IR roll and pitch with
  yaw taken as zero (yaw is not sensed).
Output: actuator vector ``[wheel_torque_cmd_Nm, m_x, m_y, m_z (A m^2), boom_length_cmd_m]``.

Laws (ref sheet "pitch loop", "roll-yaw correction"; numbers from config):
- Pitch loop (overdamped PD on IR pitch and gyro): for the 3-1-2 sequence the pitch rate relative to O is
  theta' = omega_y + w0 cos(phi) cos(psi) - sin(phi) psi', estimated as gyro + w0 cos(phi_IR) (yaw and its
  rate are not sensed; at 20 deg roll dropping cos(phi) would bias the rate by 6 % of w0 and the pitch by
  ~0.6 deg). The
  wheel motor torque accelerates the body about +y (dynamics.py) by the same amount, so
  ``T_w = I_yy (-w_n^2 (theta - theta_bias) - 2 zeta w_n theta_dot)`` places the closed-loop poles at
  ``w_n`` with damping ``zeta`` (the gravity-gradient pitch stiffness 3 w0^2 (Izz - Ixx) ~ 1e-3 N m/rad is
  two orders below I_yy w_n^2 and is left to the loop).
- Momentum dump: starts when |tach - nominal| > band, ends when inside ``dump_stop_fraction * band``. With the
  pitch held, an external torque T_y changes the wheel momentum by dh/dt = -T_y, so the desired torque is
  ``T = [0, gain * dh_excess, 0]`` and the X/Z dipole ``m = B x T / |B|^2`` (scaled down uniformly to the
  coil limits) gives ``m x B = T`` minus its component along B.
- Roll-yaw correction (mission mode): the IR roll is averaged over one nutation period
  (2 pi sqrt(Ixx Izz) / h_w = 154 s, seed Eq. 26): with Ixx = 20 kg m^2 the coil's switching excites a
  nutation of several degrees in roll, and a bang-bang law on the raw roll pumps it into a limit cycle.
  Within ``rollyaw_equator_window_deg`` of a node the averaged roll measures
  the right-ascension error (seed Eq. 31 at beta = 0, pi: alpha = phi / (sin i cos beta)); within
  ``rollyaw_pole_window_deg`` of a pole, the declination error (delta = -phi / sin beta). When |error| >
  ``rollyaw_error_bound_deg`` the pitch (Y) coil fires at full dipole with the sign that reduces that error.
  The torque m_y (y_B x B) precesses the pitch axis (antiparallel to H, |H| ~ h_w): with y_B in O ~
  [-psi, 1, phi], dphi/dt = m_y B_x / |H| and dpsi/dt = m_y B_z / |H|, so by the inverse of Eqs. 31-32
  d(alpha sin i)/dt = m_y (B_x cos u - B_z sin u) / |H| and d(delta)/dt = -m_y (B_x sin u + B_z cos u) / |H|;
  the sign of m_y makes error * rate < 0. The coil also moves the other error (near the poles the vertical
  field turns a Dec correction mostly into an RA change), so it fires only when its rate on the measured error
  is at least ``rollyaw_min_authority_ratio`` times its rate on the other one.
- Modes: ``mission`` = all three; ``pitch_only`` = pitch loop + momentum dump (no roll-yaw coil);
  ``standby`` = wheel torque 0 and coils off. ``coils_enabled = false`` zeroes every dipole command.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from .errors import ParameterError
from .params import validate_value

__all__ = ["FlightLogic", "fsw_step_member", "fsw_step_batch", "fsw_param_vector", "MODES", "COMMANDS",
           "NFS", "NFP"]

MODES = ("mission", "pitch_only", "standby")
COMMANDS = ("boom_length_m", "pitch_bias_deg", "rollyaw_error_bound_deg", "dump_band_rpm", "coils_enabled",
            "fsw_mode")
RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)

# per-member flight-logic state (float64 vector)
F_MODE, F_COILS, F_BIAS, F_BAND, F_BOUND, F_BOOM, F_DUMP, F_FIREX, F_FIREY, F_FIREZ, F_RYKIND, F_RYERR = range(12)
F_RSUM, F_RIDX, F_RCOUNT, F_RFILT = 12, 13, 14, 15
F_RING = 16                 # ring buffer of IR roll samples (nutation-period moving average) starts here
RING_MAX = 600
# last valid measurement of each sensor (a NaN measurement = invalid, e.g. fault dropout): held in its place
F_LROLL, F_LPITCH, F_LGYRO, F_LTACH = F_RING + RING_MAX, F_RING + RING_MAX + 1, F_RING + RING_MAX + 2, F_RING + RING_MAX + 3
NFS = F_RING + RING_MAX + 4
# constant per-member logic parameters
P_WN, P_ZETA, P_IYY, P_STOP, P_GAIN, P_EQWIN, P_POLEWIN, P_NOM, P_JW, P_MX, P_MY, P_MZ, P_SINI, P_AUTH, P_NAVG = range(15)
NFP = 15


def fsw_param_vector(params: Any) -> np.ndarray:
    """Constant logic parameters of one member (layout ``P_*`` of this module)."""
    d2r = math.pi / 180.0
    fp = np.zeros(NFP)
    fp[P_WN] = params["pitch_loop_natural_frequency_rad_s"]
    fp[P_ZETA] = params["pitch_loop_damping"]
    fp[P_IYY] = params["inertia_Iyy_kg_m2"]
    fp[P_STOP] = params["dump_stop_fraction"]
    fp[P_GAIN] = params["dump_gain_1_s"]
    fp[P_EQWIN] = params["rollyaw_equator_window_deg"] * d2r
    fp[P_POLEWIN] = params["rollyaw_pole_window_deg"] * d2r
    fp[P_NOM] = params["wheel_speed_nominal_rpm"]
    fp[P_JW] = params["wheel_inertia_kg_m2"]
    fp[P_MX] = params["coil_dipole_max_x_A_m2"]
    fp[P_MY] = params["coil_dipole_max_y_A_m2"]
    fp[P_MZ] = params["coil_dipole_max_z_A_m2"]
    fp[P_SINI] = math.sin(params["orbit_inclination_deg"] * d2r)
    fp[P_AUTH] = params["rollyaw_min_authority_ratio"]
    # nutation period of a momentum-biased body: 2 pi sqrt(Ixx Izz) / h_w (153.9 s for Magsat, seed Eq. 26)
    h_w = params["wheel_inertia_kg_m2"] * params["wheel_speed_nominal_rpm"] / RPM_PER_RAD_S
    t_nut = 2.0 * math.pi * math.sqrt(params["inertia_Ixx_kg_m2"] * params["inertia_Izz_kg_m2"]) / h_w
    fp[P_NAVG] = float(min(RING_MAX, max(1, round(t_nut / params["control_period_s"]))))
    return fp


def initial_state_vector(params: Any, boom_cmd_m: float | None = None) -> np.ndarray:
    """Flight-logic state at power-on from the ground-settable values in config."""
    d2r = math.pi / 180.0
    st = np.zeros(NFS)
    st[F_MODE] = MODES.index(params["fsw_mode"])
    st[F_COILS] = 1.0 if params["coils_enabled"] else 0.0
    st[F_BIAS] = params["pitch_bias_deg"] * d2r
    st[F_BAND] = params["dump_band_rpm"]
    st[F_BOUND] = params["rollyaw_error_bound_deg"] * d2r
    st[F_BOOM] = params["trim_boom_length_initial_m"] if boom_cmd_m is None else boom_cmd_m
    st[F_LTACH] = params["wheel_speed_nominal_rpm"]
    return st


@njit(cache=True)
def _wrap(a: float) -> float:
    return a - 2.0 * math.pi * math.ceil((a - math.pi) / (2.0 * math.pi))


@njit(cache=True, inline="always")
def fsw_step_member(meas: np.ndarray, ephem: np.ndarray, st: np.ndarray, fp: np.ndarray,
                    act: np.ndarray) -> None:
    """One control step of the logic for one member: updates ``st`` and writes ``act`` (NA,) in place."""
    roll, pitch, gyro, tach = meas[0], meas[1], meas[2], meas[3]
    # invalid (NaN) measurements: the last valid value is held; no roll average update and no roll-yaw firing
    # on an IR gap (docs/FAULTS.md, "dropout")
    ir_ok = roll == roll and pitch == pitch
    if ir_ok:
        st[F_LROLL] = roll
        st[F_LPITCH] = pitch
    else:
        roll = st[F_LROLL]
        pitch = st[F_LPITCH]
    if gyro == gyro:
        st[F_LGYRO] = gyro
    else:
        gyro = st[F_LGYRO]
    if tach == tach:
        st[F_LTACH] = tach
    else:
        tach = st[F_LTACH]
    u, w0 = ephem[0], ephem[1]
    mode = int(st[F_MODE])
    # IR roll averaged over one nutation period (the nutation excited by coil switching averages out)
    n_avg = int(fp[P_NAVG])
    if ir_ok:
        idx = int(st[F_RIDX])
        if st[F_RCOUNT] >= n_avg:
            st[F_RSUM] -= st[F_RING + idx]
        else:
            st[F_RCOUNT] += 1.0
        st[F_RING + idx] = roll
        st[F_RSUM] += roll
        st[F_RIDX] = float((idx + 1) % n_avg)
    # no valid IR sample since power-up (e.g. an fsw restarted inside an IR dropout): no roll estimate yet
    roll_avg = st[F_RSUM] / st[F_RCOUNT] if st[F_RCOUNT] > 0.0 else math.nan
    st[F_RFILT] = roll_avg
    act[:] = 0.0
    act[4] = st[F_BOOM]
    st[F_FIREX] = 0.0
    st[F_FIREY] = 0.0
    st[F_FIREZ] = 0.0
    st[F_RYKIND] = 0.0
    st[F_RYERR] = 0.0
    if mode == 2:          # standby
        st[F_DUMP] = 0.0
        return
    # pitch loop
    wn, zeta = fp[P_WN], fp[P_ZETA]
    rate = gyro + w0 * math.cos(roll)     # theta' = w_y + w0 cos(phi) cos(psi) - sin(phi) psi'; yaw unknown -> 0
    act[0] = fp[P_IYY] * (-wn * wn * (pitch - st[F_BIAS]) - 2.0 * zeta * wn * rate)
    # estimated field in B: b_B = R_y(pitch) R_x(roll) b_O (yaw unknown, taken 0)
    bo0, bo1, bo2 = ephem[2], ephem[3], ephem[4]
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp_ = math.cos(pitch), math.sin(pitch)
    t1 = cr * bo1 + sr * bo2          # R_x(roll)
    t2 = -sr * bo1 + cr * bo2
    bx = cp * bo0 - sp_ * t2          # R_y(pitch)
    by = t1
    bz = sp_ * bo0 + cp * t2
    b2 = bx * bx + by * by + bz * bz
    # momentum dump
    dev = tach - fp[P_NOM]
    band = st[F_BAND]
    if st[F_DUMP] < 0.5:
        if abs(dev) > band:
            st[F_DUMP] = 1.0
    elif abs(dev) < fp[P_STOP] * band:
        st[F_DUMP] = 0.0
    coils = st[F_COILS] > 0.5
    if st[F_DUMP] > 0.5 and coils and b2 > 0.0:
        ty = fp[P_GAIN] * dev / RPM_PER_RAD_S * fp[P_JW]
        mx = -bz * ty / b2               # m = B x T / |B|^2 with T = [0, ty, 0]
        mz = bx * ty / b2
        s = 1.0
        if abs(mx) > fp[P_MX]:
            s = min(s, fp[P_MX] / abs(mx))
        if abs(mz) > fp[P_MZ]:
            s = min(s, fp[P_MZ] / abs(mz))
        act[1] = mx * s
        act[3] = mz * s
        st[F_FIREX] = 1.0 if act[1] != 0.0 else 0.0
        st[F_FIREZ] = 1.0 if act[3] != 0.0 else 0.0
    # roll-yaw correction by the pitch coil
    if mode == 0 and coils:
        du_node = min(abs(_wrap(u)), abs(_wrap(u - math.pi)))
        du_pole = min(abs(_wrap(u - 0.5 * math.pi)), abs(_wrap(u + 0.5 * math.pi)))
        err = 0.0
        kind = 0
        if st[F_RCOUNT] < n_avg or not ir_ok:
            kind = 0               # no full nutation period of roll samples yet, or no valid IR now
        elif du_node < fp[P_EQWIN]:
            err = roll_avg / (fp[P_SINI] * math.cos(u))
            kind = 1
        elif du_pole < fp[P_POLEWIN]:
            err = -roll_avg / math.sin(u)
            kind = 2
        if kind > 0:
            st[F_RYKIND] = kind
            st[F_RYERR] = err
            # rates per unit dipole (times |H|) of alpha sin i and delta (small angles, Eqs. 31-32 inverse)
            cu, su = math.cos(u), math.sin(u)
            auth_a = bx * cu - bz * su
            auth_d = -bx * su - bz * cu
            auth = auth_a if kind == 1 else auth_d
            other = auth_d if kind == 1 else auth_a
            if abs(err) > st[F_BOUND] and auth != 0.0 and abs(auth) >= fp[P_AUTH] * abs(other):
                sgn = 1.0 if err * auth > 0.0 else -1.0
                act[2] = -sgn * fp[P_MY]
                st[F_FIREY] = 1.0


@njit(cache=True)
def fsw_step_batch(meas: np.ndarray, ephem: np.ndarray, st: np.ndarray, fp: np.ndarray, act: np.ndarray) -> None:
    for b in range(meas.shape[0]):
        fsw_step_member(meas[b], ephem[b], st[b], fp[b], act[b])


class FlightLogic:
    """The on-board logic for a batch of ``batch`` members (see module docstring).

    ``member_params`` (optional list of Params, one per member) lets members differ in constants.
    """

    def __init__(self, params: Any, batch: int = 1, member_params: list[Any] | None = None,
                 boom_cmd_m: np.ndarray | None = None) -> None:
        plist = member_params if member_params is not None else [params] * batch
        if len(plist) != batch:
            raise ParameterError(f"member_params: expected {batch} entries, got {len(plist)}")
        self.params = params
        self.batch = batch
        self.fp = np.stack([fsw_param_vector(p) for p in plist])
        self.state = np.stack([initial_state_vector(p, None if boom_cmd_m is None else float(boom_cmd_m[i]))
                               for i, p in enumerate(plist)])
        self._boom_max = [p["trim_boom_length_max_m"] for p in plist]
        self.last_command: list[tuple[str, Any] | None] = [None] * batch
        self.last_verdict: list[tuple[bool, str] | None] = [None] * batch

    def step(self, t_s: float, measurements: np.ndarray, ephemeris: np.ndarray) -> np.ndarray:
        """One control step for every member: (B, 4) measurements, (B, 5) ephemeris -> (B, 5) actuators."""
        meas = np.ascontiguousarray(np.asarray(measurements, dtype=float).reshape(self.batch, 4))
        eph = np.ascontiguousarray(np.asarray(ephemeris, dtype=float).reshape(self.batch, 5))
        act = np.zeros((self.batch, 5))
        fsw_step_batch(meas, eph, self.state, self.fp, act)
        return act

    def apply_command(self, name: str, value: Any, member: int | None = None) -> tuple[bool, str]:
        """A ground command, range-checked against config/schema.yaml; a refused command changes nothing.

        ``member`` picks one member of the batch (valid: 0 .. batch - 1); None commands every member. A member
        outside the batch is refused with a reason naming the valid range, and nothing is recorded.
        """
        if member is not None:
            if isinstance(member, bool) or not isinstance(member, (int, np.integer)) or not 0 <= member < self.batch:
                return False, f"member = {member!r} is outside the batch (valid: 0 .. {self.batch - 1})"
            member = int(member)
        members = range(self.batch) if member is None else [member]
        try:
            if name not in COMMANDS:
                raise ParameterError(f"unknown command {name!r} (valid: {', '.join(COMMANDS)})")
            if name == "boom_length_m":
                bmax = min(self._boom_max[m] for m in members)
                try:
                    v = validate_value("trim_boom_length_initial_m", value)
                except ParameterError:
                    v = math.inf
                if not v <= bmax:
                    raise ParameterError(f"boom_length_m: {value!r} m is out of range [0.0, {bmax}]")
                col, new = F_BOOM, v
            elif name == "pitch_bias_deg":
                col, new = F_BIAS, math.radians(validate_value("pitch_bias_deg", value))
            elif name == "rollyaw_error_bound_deg":
                col, new = F_BOUND, math.radians(validate_value("rollyaw_error_bound_deg", value))
            elif name == "dump_band_rpm":
                col, new = F_BAND, validate_value("dump_band_rpm", value)
            elif name == "coils_enabled":
                col, new = F_COILS, 1.0 if validate_value("coils_enabled", value) else 0.0
            else:
                col, new = F_MODE, float(MODES.index(validate_value("fsw_mode", value)))
        except ParameterError as exc:
            verdict = (False, str(exc))
        else:
            for m in members:
                self.state[m, col] = new
            verdict = (True, f"{name} = {value!r} accepted")
        for m in members:
            self.last_command[m] = (name, value)
            self.last_verdict[m] = verdict
        return verdict

    def status(self, member: int = 0) -> dict[str, Any]:
        s = self.state[member]
        kind = ("none", "right_ascension", "declination")[int(s[F_RYKIND])]
        lc, lv = self.last_command[member], self.last_verdict[member]
        return {
            "mode": MODES[int(s[F_MODE])], "coils_enabled": bool(s[F_COILS] > 0.5),
            "pitch_bias_deg": math.degrees(s[F_BIAS]), "dump_band_rpm": float(s[F_BAND]),
            "rollyaw_error_bound_deg": math.degrees(s[F_BOUND]), "boom_length_cmd_m": float(s[F_BOOM]),
            "dump_active": bool(s[F_DUMP] > 0.5), "coil_x_firing": bool(s[F_FIREX] > 0.5),
            "coil_y_firing": bool(s[F_FIREY] > 0.5), "coil_z_firing": bool(s[F_FIREZ] > 0.5),
            "rollyaw_window": kind, "rollyaw_error_deg": math.degrees(s[F_RYERR]),
            "last_command": None if lc is None else {"name": lc[0], "value": lc[1]},
            "last_verdict": None if lv is None else {"accepted": lv[0], "reason": lv[1]},
        }
