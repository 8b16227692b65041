"""Rigid body + momentum wheel (gyrostat) dynamics, fully nonlinear, with fixed-step RK4 in numba.

State per member ``x`` (9,): ``[q_BN (4, scalar-last), omega_BN_B_rad_s (3), h_wheel_Nms, boom_length_m]``.

Model (Hughes, "Spacecraft Attitude Dynamics", 1986, Sec. 3.4, gyrostat with one axial wheel):
the wheel spins about ``a = -y_B``; ``h_wheel_Nms`` is the wheel's absolute axial angular momentum
``J_w (a . omega + Omega_rel)``; ``I`` (config inertia, full tensor incl. products) is the spacecraft inertia
with the wheel's axial inertia excluded, so the total angular momentum is exactly ``H = I omega + a h``::

    I omega' = T_ext - omega x (I omega + a h) - a h'          (Euler's equation with the wheel)
    h'       = T_motor + T_friction(Omega_rel)                   (INTERFACES: dh/dt = +motor torque)
    q'       = 1/2 q (x)_Hamilton [omega, 0]                     (frames.py conventions)

The motor torque is limited to ``wheel_torque_max_Nm`` and cut when it would drive ``|Omega_rel|`` beyond
``wheel_speed_max_rpm``; friction is viscous + Coulomb on ``Omega_rel = h / J_w + omega_y``.
The trim boom length moves toward its command at ``trim_boom_rate_m_s`` (an exact ramp, applied per step).

External torques (``external_torque_B``): gravity gradient with the full inertia tensor
(``gravity_gradient.gg_torque_B``), aerodynamics (seed coefficient model ``aerodynamics.coefficient_torque_B``
plus the centre-of-mass offset drag torque, or the Eq. 3 panel model), magnetic ``m x B``
(``magnetics.coil_torque_B``) from the delivered coil dipole + residual dipole, and a cannonball solar
radiation pressure force acting at an offset centre of pressure (zero in eclipse), scaled per member.

Per-member physics parameters travel as one float64 vector ``pv`` (layout ``PV_*``), built by
``physics_vector(params)``; the environment at an instant is one packed row ``env`` (layout ``ENV_*``).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from .frames import dcm_from_quat, dcm_ON, euler312_from_dcm, quat_hamilton

__all__ = [
    "IQ", "IW", "IH", "IL", "NX", "NA", "NE", "ENV", "PV", "NPV", "physics_vector", "panel_geometry",
    "rigid_body_rhs", "wheel_net_torque", "external_torque_B", "delivered_dipole_B", "dynamics_rhs",
    "rk4_step", "srp_torque_B", "angular_momentum_N", "kinetic_energy",
]

# state layout
IQ, IW, IH, IL = 0, 4, 7, 8
NX = 9
# actuator vector: [wheel_torque_cmd_Nm, m_x, m_y, m_z (A m^2), boom_length_cmd_m]
A_TW, A_M, A_L = 0, 1, 4
NA = 5

# packed environment row (one instant): see sim/plant.py pack_environment
ENV = dict(R=0, V=3, RHO=6, LAM=7, WXR=8, B=11, SUN=14, ECL=17, U=18, NMOT=19, F=20)
NE = 21
E_R, E_V, E_RHO, E_LAM, E_WXR, E_B, E_SUN, E_ECL = 0, 3, 6, 7, 8, 11, 14, 17

# physics vector layout
PV = dict(I=0, IINV=9, JW=18, TWMAX=19, FVISC=20, FCOUL=21, WMAX=22, MMAX=23, GERR=26, MRES=27,
          BOOMRATE=30, DENS=31, SUPER=32, GG=33, AERO=34, MAG=35, SRP=36, MU=37, N0=38, NL=41, NJ=44,
          NLLIN=53, ROOT=56, CDA=57, DCOM=58, SRPA=61, SRPREFL=62, SRPCP=63, PSRP=66)
NPV = 67
P_I, P_IINV, P_JW, P_TWMAX, P_FVISC, P_FCOUL, P_WMAX = 0, 9, 18, 19, 20, 21, 22
P_MMAX, P_GERR, P_MRES, P_BOOMRATE, P_DENS, P_SUPER = 23, 26, 27, 30, 31, 32
P_GG, P_AERO, P_MAG, P_SRP, P_MU = 33, 34, 35, 36, 37
P_N0, P_NL, P_NJ, P_NLLIN, P_ROOT, P_CDA, P_DCOM = 38, 41, 44, 53, 56, 57, 58
P_SRPA, P_SRPREFL, P_SRPCP, P_PSRP = 61, 62, 63, 66

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)


def physics_vector(params: Any, srp_scale: float | None = None) -> np.ndarray:
    """Pack one member's physics parameters (a Params) into the float64 vector ``pv`` (layout ``PV``).

    ``srp_scale`` multiplies the SRP torque (default 1 if ``srp_enabled`` else 0).
    Inertia and aero coefficients come from the env layer's converters so both layers read them alike.
    """
    from .aerodynamics import aero_coefficients_from_params
    from .gravity_gradient import inertia_from_params

    p = params
    pv = np.zeros(NPV)
    inertia = np.asarray(inertia_from_params(p), dtype=float)
    pv[P_I:P_I + 9] = inertia.ravel()
    pv[P_IINV:P_IINV + 9] = np.linalg.inv(inertia).ravel()
    pv[P_JW] = p["wheel_inertia_kg_m2"]
    pv[P_TWMAX] = p["wheel_torque_max_Nm"]
    pv[P_FVISC] = p["wheel_friction_viscous_Nm_s"]
    pv[P_FCOUL] = p["wheel_friction_coulomb_Nm"]
    pv[P_WMAX] = p["wheel_speed_max_rpm"] / RPM_PER_RAD_S
    pv[P_MMAX:P_MMAX + 3] = [p["coil_dipole_max_x_A_m2"], p["coil_dipole_max_y_A_m2"], p["coil_dipole_max_z_A_m2"]]
    pv[P_GERR] = p["coil_gain_error_fraction"]
    pv[P_MRES:P_MRES + 3] = [p["residual_dipole_x_A_m2"], p["residual_dipole_y_A_m2"], p["residual_dipole_z_A_m2"]]
    pv[P_BOOMRATE] = p["trim_boom_rate_m_s"]
    pv[P_DENS] = p["atmosphere_density_scale"]
    pv[P_SUPER] = p["atmosphere_superrotation_scale"]
    pv[P_GG] = 1.0 if p["gravity_gradient_enabled"] else 0.0
    pv[P_AERO] = 0.0 if not p["aero_enabled"] else (1.0 if p["aero_model"] == "coefficient" else 2.0)
    pv[P_MAG] = 1.0 if p["magnetic_torque_enabled"] else 0.0
    pv[P_SRP] = (1.0 if p["srp_enabled"] else 0.0) if srp_scale is None else float(srp_scale)
    pv[P_MU] = p["earth_mu_km3_s2"] * 1e9
    n0, nl, nj, nl_lin, root, cda, d_b = aero_coefficients_from_params(p)
    pv[P_N0:P_N0 + 3] = n0
    pv[P_NL:P_NL + 3] = nl
    pv[P_NJ:P_NJ + 9] = np.asarray(nj, dtype=float).ravel()
    pv[P_NLLIN:P_NLLIN + 3] = nl_lin
    pv[P_ROOT] = root
    pv[P_CDA] = cda
    pv[P_DCOM:P_DCOM + 3] = d_b
    pv[P_SRPA] = p["srp_area_m2"]
    pv[P_SRPREFL] = p["srp_reflectivity"]
    pv[P_SRPCP:P_SRPCP + 3] = [p["srp_cp_offset_x_m"], p["srp_cp_offset_y_m"], p["srp_cp_offset_z_m"]]
    pv[P_PSRP] = p["solar_pressure_N_m2"]
    return pv


def panel_geometry(params: Any) -> tuple:
    """The env layer's panel description (tuple of arrays) for ``aerodynamics.panel_torque_B``."""
    from .aerodynamics import panel_geometry_from_params

    return tuple(panel_geometry_from_params(params))


@njit(cache=True)
def mv3(c: np.ndarray, v: np.ndarray) -> np.ndarray:
    """3x3 matrix times 3-vector without BLAS (numba's matmul calls BLAS, slow for 3x3)."""
    out = np.empty(3)
    for i in range(3):
        out[i] = c[i, 0] * v[0] + c[i, 1] * v[1] + c[i, 2] * v[2]
    return out


@njit(cache=True)
def mtv3(c: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Transposed 3x3 matrix times 3-vector."""
    out = np.empty(3)
    for i in range(3):
        out[i] = c[0, i] * v[0] + c[1, i] * v[1] + c[2, i] * v[2]
    return out


@njit(cache=True)
def mmt3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a times b-transposed for 3x3 matrices."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[j, 0] + a[i, 1] * b[j, 1] + a[i, 2] * b[j, 2]
    return out


@njit(cache=True)
def rigid_body_rhs(x: np.ndarray, inertia: np.ndarray, inertia_inv: np.ndarray, torque_ext_B: np.ndarray,
                   h_dot: float) -> np.ndarray:
    """Gyrostat derivative for a given external torque (N m, B) and wheel momentum rate h_dot (N m)."""
    q = x[IQ:IQ + 4]
    w = x[IW:IW + 3]
    h = x[IH]
    hb = mv3(inertia, w)
    hb[1] -= h                      # + a h, a = -y_B
    rhs = torque_ext_B - np.cross(w, hb)
    rhs[1] += h_dot                 # - a h'
    xd = np.zeros(NX)
    wq = np.zeros(4)
    wq[0:3] = w
    xd[IQ:IQ + 4] = 0.5 * quat_hamilton(q, wq)
    xd[IW:IW + 3] = mv3(inertia_inv, rhs)
    xd[IH] = h_dot
    return xd


@njit(cache=True)
def wheel_net_torque(x: np.ndarray, motor_cmd_Nm: float, pv: np.ndarray) -> float:
    """h' = limited motor torque + friction on the relative wheel speed (N m)."""
    jw = pv[P_JW]
    omega_rel = x[IH] / jw + x[IW + 1]        # Omega_rel = h/J_w - a.omega, a.omega = -omega_y
    tmax = pv[P_TWMAX]
    tm = min(tmax, max(-tmax, motor_cmd_Nm))
    if (omega_rel >= pv[P_WMAX] and tm > 0.0) or (omega_rel <= -pv[P_WMAX] and tm < 0.0):
        tm = 0.0
    tf = -pv[P_FVISC] * omega_rel
    if omega_rel > 0.0:
        tf -= pv[P_FCOUL]
    elif omega_rel < 0.0:
        tf += pv[P_FCOUL]
    return tm + tf


@njit(cache=True)
def delivered_dipole_B(m_cmd_B: np.ndarray, pv: np.ndarray) -> np.ndarray:
    """Coil dipole actually produced (A m^2, B): per-axis limit, gain error, plus the residual dipole."""
    m = np.empty(3)
    for k in range(3):
        mx = pv[P_MMAX + k]
        m[k] = min(mx, max(-mx, m_cmd_B[k])) * (1.0 + pv[P_GERR]) + pv[P_MRES + k]
    return m


@njit(cache=True)
def srp_torque_B(sun_B: np.ndarray, in_eclipse: float, pv: np.ndarray) -> np.ndarray:
    """Cannonball SRP: F = -P A (1 + refl) s_hat (away from the Sun), applied at the cp offset: T = d x F."""
    if in_eclipse > 0.5:
        return np.zeros(3)
    f = -pv[P_PSRP] * pv[P_SRPA] * (1.0 + pv[P_SRPREFL]) * sun_B
    return np.cross(pv[P_SRPCP:P_SRPCP + 3].copy(), f) * pv[P_SRP]


def _make_external_torque():
    from .aerodynamics import coefficient_torque_B, com_offset_torque_B, panel_torque_B, wind_angles_O
    from .gravity_gradient import gg_torque_B
    from .magnetics import coil_torque_B

    @njit(cache=True)
    def external_torque_B(x, env, m_B, pv, geom):
        """Sum of external torques (N m, B) at state x, environment row env, delivered dipole m_B (A m^2)."""
        c_bn = dcm_from_quat(x[IQ:IQ + 4])
        r_n = env[E_R:E_R + 3].copy()
        t = np.zeros(3)
        if pv[P_GG] > 0.0:
            inertia = pv[P_I:P_I + 9].copy().reshape((3, 3))
            t += gg_torque_B(mv3(c_bn, r_n), inertia, pv[P_MU])
        if pv[P_AERO] > 0.0:
            v_n = env[E_V:E_V + 3].copy()
            rho = env[E_RHO] * pv[P_DENS]
            lam = 1.0 + pv[P_SUPER] * (env[E_LAM] - 1.0)
            vrel_n = v_n - lam * env[E_WXR:E_WXR + 3]
            vrel_b = mv3(c_bn, vrel_n)
            if pv[P_AERO] < 1.5:
                c_on = dcm_ON(r_n, v_n)
                vrel_o = mv3(c_on, vrel_n)
                _, theta_s, psi_s = wind_angles_O(vrel_o)
                psi, phi, theta = euler312_from_dcm(mmt3(c_bn, c_on))
                pd = 0.5 * rho * (vrel_n[0] ** 2 + vrel_n[1] ** 2 + vrel_n[2] ** 2)
                nj = pv[P_NJ:P_NJ + 9].copy().reshape((3, 3))
                t += coefficient_torque_B(pd, phi, theta, psi, theta_s, psi_s, x[IL], pv[P_N0:P_N0 + 3].copy(),
                                          pv[P_NL:P_NL + 3].copy(), nj, pv[P_NLLIN:P_NLLIN + 3].copy(), pv[P_ROOT])
                t += com_offset_torque_B(pd, vrel_b, pv[P_CDA], pv[P_DCOM:P_DCOM + 3].copy())
            else:
                t += panel_torque_B(vrel_b, rho, x[IL], *geom)
        if pv[P_MAG] > 0.0:
            t += coil_torque_B(m_B, mv3(c_bn, env[E_B:E_B + 3].copy()))
        if pv[P_SRP] != 0.0:
            t += srp_torque_B(mv3(c_bn, env[E_SUN:E_SUN + 3].copy()), env[E_ECL], pv)
        return t

    return external_torque_B


external_torque_B = _make_external_torque()


@njit(cache=True)
def dynamics_rhs(x: np.ndarray, env: np.ndarray, act: np.ndarray, pv: np.ndarray, geom: tuple) -> np.ndarray:
    """Full nonlinear RHS x' = f(x, env, act): torques, gyrostat, boom ramp rate (for linearization)."""
    m_b = delivered_dipole_B(act[A_M:A_M + 3], pv)
    t = external_torque_B(x, env, m_b, pv, geom)
    inertia = pv[P_I:P_I + 9].copy().reshape((3, 3))
    inertia_inv = pv[P_IINV:P_IINV + 9].copy().reshape((3, 3))
    xd = rigid_body_rhs(x, inertia, inertia_inv, t, wheel_net_torque(x, act[A_TW], pv))
    dl = act[A_L] - x[IL]
    xd[IL] = pv[P_BOOMRATE] if dl > 0.0 else (-pv[P_BOOMRATE] if dl < 0.0 else 0.0)
    return xd


@njit(cache=True)
def _boom_at(l0: float, l_cmd: float, rate: float, tau: float) -> float:
    d = l_cmd - l0
    s = rate * tau
    return l0 + min(s, max(-s, d))


@njit(cache=True)
def _stage(x, env, m_b, motor, pv, geom, inertia, inertia_inv):
    t = external_torque_B(x, env, m_b, pv, geom)
    return rigid_body_rhs(x, inertia, inertia_inv, t, wheel_net_torque(x, motor, pv))


@njit(cache=True)
def rk4_step(x: np.ndarray, env_rows: np.ndarray, act: np.ndarray, pv: np.ndarray, geom: tuple, dt: float,
             substeps: int) -> np.ndarray:
    """Advance one control period dt (s) with ``substeps`` RK4 steps; renormalize the quaternion.

    ``env_rows`` (2*substeps+1, NE): the environment at t, t + h/2, t + h, ... (h = dt/substeps).
    Actuator commands are held over the period (zero-order hold); the boom ramps exactly.
    """
    inertia = pv[P_I:P_I + 9].copy().reshape((3, 3))
    inertia_inv = pv[P_IINV:P_IINV + 9].copy().reshape((3, 3))
    m_b = delivered_dipole_B(act[A_M:A_M + 3], pv)
    motor = act[A_TW]
    h = dt / substeps
    l0 = x[IL]
    y = x.copy()
    for j in range(substeps):
        e0 = env_rows[2 * j]
        e1 = env_rows[2 * j + 1]
        e2 = env_rows[2 * j + 2]
        y[IL] = _boom_at(l0, act[A_L], pv[P_BOOMRATE], j * h)
        lm = _boom_at(l0, act[A_L], pv[P_BOOMRATE], (j + 0.5) * h)
        le = _boom_at(l0, act[A_L], pv[P_BOOMRATE], (j + 1.0) * h)
        k1 = _stage(y, e0, m_b, motor, pv, geom, inertia, inertia_inv)
        y2 = y + 0.5 * h * k1
        y2[IL] = lm
        k2 = _stage(y2, e1, m_b, motor, pv, geom, inertia, inertia_inv)
        y3 = y + 0.5 * h * k2
        y3[IL] = lm
        k3 = _stage(y3, e1, m_b, motor, pv, geom, inertia, inertia_inv)
        y4 = y + h * k3
        y4[IL] = le
        k4 = _stage(y4, e2, m_b, motor, pv, geom, inertia, inertia_inv)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        qn = math.sqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2 + y[3] ** 2)
        y[0:4] = y[0:4] / qn
        y[IL] = le
    return y


def angular_momentum_N(x: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """Total angular momentum H = I omega + a h, in N components (N m s)."""
    c_bn = dcm_from_quat(np.ascontiguousarray(x[IQ:IQ + 4]))
    hb = inertia @ x[IW:IW + 3]
    hb[1] -= x[IH]
    return c_bn.T @ hb


def kinetic_energy(x: np.ndarray, inertia: np.ndarray, wheel_inertia: float) -> float:
    """Rotational kinetic energy (J) of the gyrostat, exactly 1/2 w.I w + h^2 / (2 J_w) (Hughes 1986 Sec. 3.4).

    With no motor or friction torque h is constant, so both parts are conserved separately."""
    w = x[IW:IW + 3]
    return 0.5 * float(w @ inertia @ w) + 0.5 * x[IH] ** 2 / wheel_inertia
