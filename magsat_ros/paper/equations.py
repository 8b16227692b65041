"""The seed paper's analytic results as functions (Sellappan & Saxena, "Flight Performance and Drift
Minimization of Magsat in the Lower Atmosphere"; "Eq. N" = its equation N).

Read beside the paper: every formula line carries its equation number. Where the printed equation has a
misprint, the docstring says which and what is used instead (and why).

Conventions are those of docs/INTERFACES.md: orbit frame O (z to the geocentre, y along NON), body B from O by
psi (z), phi (x), theta (y); the wheel's angular momentum is ``[0, -h_wheel, 0]`` in B with ``h_wheel > 0``.
The seed's ``h_w`` is the body-y component of the total (wheel + orbital) angular momentum, which in these
conventions is NEGATIVE: ``h_w(seed) = -(h_wheel + Iyy w0)`` (the seed: "the gyroscopic bias included the
angular momentum due to the orbiting spacecraft"). Inertia products are the tensor's off-diagonal elements
(no minus sign), as seed Eq. 19 uses them.

Units: SI (m, s, kg, rad, N m, Pa) unless a name says otherwise.

The environment models (Eq. 1 rotation, Eq. 2 density, Eq. 18 true anomaly, the wind angles) are imported from
``magsat_ros.core`` (atmosphere, orbit, aerodynamics); the nonlinear rigid-body right-hand side is core.dynamics'.
This module only combines them into the seed's analyses. ROS-free (numpy/scipy only).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np
from scipy import integrate

__all__ = [
    "orbit_rate_rad_s", "semi_major_axis_for_period_m",
    "Eq26Result", "rollyaw_characteristic_eq26", "pitch_gg_growth_rate_1_s", "NumericalLinearization",
    "linearize_full_dynamics",
    "PitchTerms", "pitch_terms_eq19", "equilibrium_pitch_instantaneous_rad",
    "bessel_series_K1_K2", "equilibrium_pitch_integral_series_rad", "equilibrium_pitch_integral_quad_rad",
    "equilibrium_pitch_integral_exact_quad_rad", "eq23_denominator",
    "RollYawCoefficients", "rollyaw_coefficients", "rollyaw_closed_form_seed", "rollyaw_linear_exact",
    "rollyaw_eqs29_30_rhs",
    "trim_boom_length_m", "psi_star_ratio", "superrotation_profile", "singularity_density_kg_m3",
]


# ----------------------------------------------------------------------------------------------- orbit helpers
def orbit_rate_rad_s(a_m: float | np.ndarray, mu_m3_s2: float) -> float | np.ndarray:
    """Mean motion w0 = sqrt(mu / a^3) (Kepler's third law), rad/s."""
    return np.sqrt(mu_m3_s2 / np.asarray(a_m, dtype=float) ** 3)


def semi_major_axis_for_period_m(period_s: float, mu_m3_s2: float) -> float:
    """a = (mu (T / 2 pi)^2)^(1/3), m (Kepler's third law)."""
    return float((mu_m3_s2 * (period_s / (2.0 * math.pi)) ** 2) ** (1.0 / 3.0))


def _mu_m3_s2(params: Mapping[str, Any]) -> float:
    return float(params["earth_mu_km3_s2"]) * 1e9


def _inertia(params: Mapping[str, Any]) -> tuple[float, float, float, float, float, float]:
    return (float(params["inertia_Ixx_kg_m2"]), float(params["inertia_Iyy_kg_m2"]),
            float(params["inertia_Izz_kg_m2"]), float(params["inertia_Ixy_kg_m2"]),
            float(params["inertia_Ixz_kg_m2"]), float(params["inertia_Iyz_kg_m2"]))


def wheel_momentum_Nms(params: Mapping[str, Any]) -> float:
    """Nominal wheel momentum h_wheel = J_w * Omega_nominal (ref: 3.0 N m s at 1500 rpm), N m s."""
    return float(params["wheel_inertia_kg_m2"]) * float(params["wheel_speed_nominal_rpm"]) * 2.0 * math.pi / 60.0


# ------------------------------------------------------------------------------------- Eq. 26 (roll-yaw roots)
@dataclass(frozen=True)
class Eq26Result:
    """Roots of the roll-yaw characteristic equation and the periods they imply."""

    coefficients: tuple[float, float, float]  # A S^4 + B S^2 + C = 0
    roots_1_s: np.ndarray                     # the four roots S, 1/s
    nutation_period_s: float                  # the short period
    long_period_min: float                    # the long period (near the orbital period)


def rollyaw_characteristic_eq26(Ixx: float, Iyy: float, Izz: float, h_w_seed_Nms: float, w0_rad_s: float,
                                gravity_gradient: bool = False) -> Eq26Result:
    """Roll-yaw characteristic equation, seed Eq. 26 (products of inertia neglected, circular orbit).

    As printed (the seed's h_w, negative in our conventions; see the module docstring)::

        Ixx Izz S^4 + [Ixx {(Iyy - Ixx) w0 - h_w} w0 - Izz {(Izz - Iyy) w0 + h_w} w0
                       + {(Ixx - Iyy + Izz) w0 + h_w}^2] S^2
        - {(Izz - Iyy) w0 + h_w} {(Iyy - Ixx) w0 - h_w} w0^2 = 0                       (Eq. 26)

    Misprint: the printed constant term reads ``- {..} + {..} w0^2``; the product is what the determinant
    of the linearized roll-yaw equations gives (our own derivation, and the only reading whose roots are
    those of the numerical linearization). ``h_w`` here is the WHEEL momentum's body-y component only
    (``-h_wheel``): the seed's Eq. 26 is derived from Eq. 15 with the orbital momentum written out
    separately (the ``I w0`` terms).

    The printed equation is the torque-free one: its long root is exactly the orbital rate (a momentum
    vector fixed in inertial space, seen from the rotating orbit frame). The seed's quoted 92.10 min (not
    the 92.26-min orbit) needs the gravity-gradient roll stiffness 3 w0^2 (Iyy - Izz) as well; with
    ``gravity_gradient=True`` it is added to the roll stiffness (our derivation; 4 w0^2 (Iyy - Izz) in total
    with the kinematic part)::

        S^2 coefficient  += Izz 3 w0^2 (Iyy - Izz)
        constant term    -> {-(Izz - Iyy) w0 - h_w + 3 w0 (Iyy - Izz)} {(Iyy - Ixx) w0 - h_w} w0^2

    Parameters: inertias kg m^2; h_w_seed_Nms the seed's signed h_w (our -h_wheel), N m s; w0 rad/s.
    """
    hw = h_w_seed_Nms
    w0 = w0_rad_s
    A = Ixx * Izz                                                                     # Eq. 26, S^4
    k_roll = (Izz - Iyy) * w0 + hw                                                    # Eq. 26 {..}
    k_yaw = (Iyy - Ixx) * w0 - hw                                                     # Eq. 26 {..}
    B = Ixx * k_yaw * w0 - Izz * k_roll * w0 + ((Ixx - Iyy + Izz) * w0 + hw) ** 2     # Eq. 26, S^2
    C = -k_roll * k_yaw * w0 ** 2                                                     # Eq. 26 (product read)
    if gravity_gradient:
        gg_roll = 3.0 * w0 ** 2 * (Iyy - Izz)        # roll GG stiffness, circular orbit (Eq. 15 T_ga11)
        B += Izz * gg_roll                                                            # roll stiffness in S^2
        C = (-k_roll * w0 + gg_roll) * (k_yaw * w0)                                   # and in the constant
    roots = np.roots([A, 0.0, B, 0.0, C])
    freqs = np.sort(np.abs(roots.imag))[::2]        # two conjugate pairs -> (slow, fast)
    return Eq26Result((A, B, C), roots, float(2.0 * math.pi / freqs[1]), float(2.0 * math.pi / freqs[0] / 60.0))


def pitch_gg_growth_rate_1_s(Ixx: float, Iyy: float, Izz: float, w0_rad_s: float) -> float:
    """Pitch alone, circular orbit, no control: Iyy theta'' = 3 w0^2 (Izz - Ixx) theta (Eq. 19 with P_d = 0,
    e = 0, Ixz = 0): growth rate sqrt(3 (Izz - Ixx) / Iyy) w0 (real for Izz > Ixx: unstable), 1/s."""
    return float(w0_rad_s * math.sqrt(max(3.0 * (Izz - Ixx) / Iyy, 0.0)))


# ------------------------------------------------------------ numerical linearization of the full dynamics
@dataclass(frozen=True)
class NumericalLinearization:
    jacobian: np.ndarray           # (6,6) d[rho_BO_dot, omega_dot]/d[rho_BO, omega_BN_B]
    eigenvalues_1_s: np.ndarray
    nutation_period_s: float
    long_period_min: float
    pitch_growth_rate_1_s: float
    orbit_period_min: float


def linearize_full_dynamics(params: Mapping[str, Any], orbit_period_s: float,
                            step: float = 1e-6) -> NumericalLinearization:
    """Finite-difference Jacobian of the engine's nonlinear rigid body + wheel RHS about the orbit-frame
    equilibrium in a circular orbit with gravity gradient only (no aero, no coils, wheel torque 0).

    State: rho (small rotation vector of B relative to O, rad) and omega_BN_B (rad/s). At a perturbed state
    the body attitude is q_BN = q(rho) (x) q_ON; the engine's ``rigid_body_rhs`` gives omega_dot with the
    env's ``gg_torque_B`` at r_B = dcm_BN r_N; rho_dot = omega_BN_B - dcm_BO omega_ON_O (first order, the
    term 1/2 rho x omega_BO vanishes in the Jacobian because omega_BO = 0 at the equilibrium).
    Central differences with relative step ``step``. Eigenvalues: two imaginary pairs (nutation, long
    period) and the pitch pair +-lambda (gravity-gradient unstable for Izz > Ixx).
    """
    from ..core import dynamics, frames, gravity_gradient

    mu = _mu_m3_s2(params)
    a_m = semi_major_axis_for_period_m(orbit_period_s, mu)
    w0 = float(orbit_rate_rad_s(a_m, mu))
    r_N = np.array([a_m, 0.0, 0.0])
    v_N = np.array([0.0, a_m * w0, 0.0])
    dcm_ON = np.ascontiguousarray(frames.dcm_ON(r_N, v_N))
    I_B = np.ascontiguousarray(gravity_gradient.inertia_from_params(params), dtype=float)
    I_inv = np.linalg.inv(I_B)
    h_wheel = wheel_momentum_Nms(params)
    L = float(params["trim_boom_length_initial_m"])
    omega_ON_N = np.array([0.0, 0.0, w0])        # orbit normal h along +z_N for this r, v
    q_ON = np.asarray(frames.quat_from_dcm(dcm_ON), dtype=float)

    def f(z: np.ndarray) -> np.ndarray:
        rho = z[:3]
        ang = float(np.linalg.norm(rho))
        # passive small rotation: dcm_BO = exp(-[rho x]) (frame rotated by +rho), via Rodrigues
        K = np.array([[0.0, -rho[2], rho[1]], [rho[2], 0.0, -rho[0]], [-rho[1], rho[0], 0.0]])
        if ang > 0:
            dcm_BO = (np.eye(3) - math.sin(ang) / ang * K + (1 - math.cos(ang)) / ang ** 2 * K @ K)
        else:
            dcm_BO = np.eye(3)
        q_BO = np.asarray(frames.quat_from_dcm(np.ascontiguousarray(dcm_BO)), dtype=float)
        q_BN = np.asarray(frames.quat_mul(q_BO, q_ON), dtype=float)
        dcm_BN = np.asarray(frames.dcm_from_quat(q_BN))
        x = np.concatenate([q_BN, z[3:], [h_wheel, L]])
        r_B = dcm_BN @ r_N
        torque = np.asarray(gravity_gradient.gg_torque_B(np.ascontiguousarray(r_B), I_B, mu))
        xdot = np.asarray(dynamics.rigid_body_rhs(x, I_B, I_inv, torque, 0.0))
        omega_BO_B = z[3:] - dcm_BN @ omega_ON_N
        return np.concatenate([omega_BO_B, xdot[4:7]])

    z0 = np.concatenate([np.zeros(3), np.asarray(frames.dcm_from_quat(q_ON)) @ omega_ON_N])
    J = np.zeros((6, 6))
    for k in range(6):
        hk = step * (1.0 if k < 3 else w0)
        dz = np.zeros(6)
        dz[k] = hk
        J[:, k] = (f(z0 + dz) - f(z0 - dz)) / (2.0 * hk)
    ev = np.linalg.eigvals(J)
    osc = np.sort(np.abs(ev.imag[np.abs(ev.imag) > 1e-9]))
    osc = np.unique(np.round(osc, 15))
    real = ev.real[np.abs(ev.imag) <= 1e-9]
    return NumericalLinearization(J, ev, float(2 * math.pi / osc.max()), float(2 * math.pi / osc.min() / 60.0),
                                  float(real.max()) if real.size else 0.0, orbit_period_s / 60.0)


# ------------------------------------------------------- pitch channel: Eqs. 16-19 (instantaneous equilibrium)
@dataclass(frozen=True)
class PitchTerms:
    """Pitch-axis (row 2) terms of Eq. 15 at one point of the orbit, from Eq. 19."""

    f_rad: np.ndarray
    K_Nm: np.ndarray          # kinematic stiffness K22 (zero: the orbit frame turns about the pitch axis)
    T_g0_Nm: np.ndarray       # bias gravity-gradient torque 3 w0^2 g(f) Ixz
    T_ga_Nm_rad: np.ndarray   # gravity-gradient stiffness -3 w0^2 g(f) (Ixx - Izz)
    p0_Nm: np.ndarray         # -Iyy f''
    P_d_Pa: np.ndarray        # dynamic pressure rho V_sc^2 / 2
    theta_star_rad: np.ndarray


def _true_anomaly_dot(f: np.ndarray, e: float, w0: float) -> tuple[np.ndarray, np.ndarray]:
    """f' = w0 (1 + e cos f)^2 / (1 - e^2)^(3/2) and f'' = -2 e sin f f'^2 / (1 + e cos f) (Kepler), rad/s."""
    fd = w0 * (1.0 + e * np.cos(f)) ** 2 / (1.0 - e * e) ** 1.5
    fdd = -2.0 * e * np.sin(f) * fd ** 2 / (1.0 + e * np.cos(f))
    return fd, fdd


def pitch_terms_eq19(M_rad: np.ndarray, a_m: float, e: float, params: Mapping[str, Any],
                     density_kg_m3: Callable[[np.ndarray], np.ndarray] | None = None,
                     Ixz_kg_m2: float | None = None) -> PitchTerms:
    """Terms of Eq. 15's pitch row, derived from Eq. 19 (the seed gives only the general form Eq. 15).

    Eq. 19:  Iyy (theta'' - f'') = P_d [N_B2 + N_J22 (theta + theta*)]
                                   - 3 w0^2 (1 + 3 e cos f) / (1 - e^2)^3 [-Ixz + (Ixx - Izz) theta]
    Written as Eq. 15, M theta'' + C theta' + K theta + p0 = P_d[..] + T_g0 + T_ga theta, this gives for the
    pitch axis (our derivation):
        M = Iyy;  C = 0;  K = 0 (the orbit frame rotates about the pitch axis itself, so the gyroscopic terms
        that give roll and yaw a kinematic stiffness vanish at zero roll and yaw);
        p0 = -Iyy f''  (the orbit frame's angular acceleration; f'' from Kepler, zero for a circular orbit);
        T_g0 = 3 w0^2 g(f) Ixz,  T_ga = -3 w0^2 g(f) (Ixx - Izz),  g(f) = (1 + 3 e cos f) / (1 - e^2)^3.
    M is the mean anomaly; f from Eq. 18 (the env's ``true_anomaly_series``); theta* from Eq. 13; P_d with
    V_d^2 ~ V_sc^2 = mu (2/r - 1/a) (the seed's approximation before Eq. 21); density from ``density_kg_m3(h_km)``
    (default: Eq. 2 with the configured k and scale height, the env's ``density_exponential``).
    """
    from ..core import orbit as orb

    M = np.asarray(M_rad, dtype=float)
    mu = _mu_m3_s2(params)
    Ixx, Iyy, Izz, _, Ixz_p, _ = _inertia(params)
    Ixz = Ixz_p if Ixz_kg_m2 is None else float(Ixz_kg_m2)
    w0 = float(orbit_rate_rad_s(a_m, mu))
    f = np.asarray(orb.true_anomaly_eq18(M, e), dtype=float)                      # Eq. 18
    r = a_m * (1.0 - e * e) / (1.0 + e * np.cos(f))
    h_km = r / 1e3 - float(params["earth_radius_km"])
    rho = _density_fn(params, density_kg_m3)(h_km)                                 # Eq. 2
    V2 = mu * (2.0 / r - 1.0 / a_m)
    P_d = 0.5 * rho * V2                                                           # Eq. 4, V_d ~ V_sc
    theta_star = -e * np.sin(f) / (1.0 + e * np.cos(f))                            # Eq. 13
    g = (1.0 + 3.0 * e * np.cos(f)) / (1.0 - e * e) ** 3                           # Eq. 19
    _, fdd = _true_anomaly_dot(f, e, w0)
    return PitchTerms(f, np.zeros_like(f), 3.0 * w0 ** 2 * g * Ixz, -3.0 * w0 ** 2 * g * (Ixx - Izz),
                      -Iyy * fdd, P_d, theta_star)


def _density_fn(params: Mapping[str, Any], fn: Callable[[np.ndarray], np.ndarray] | None
                ) -> Callable[[np.ndarray], np.ndarray]:
    if fn is not None:
        return fn
    from ..core import atmosphere

    k = float(params["atmosphere_density_k_kg_m3"]) * float(params["atmosphere_density_scale"])
    H = float(params["atmosphere_scale_height_km"])
    return lambda h_km: np.asarray(atmosphere.density_exponential(h_km, k, H), dtype=float)


def _aero_pitch(params: Mapping[str, Any], L_m: float) -> tuple[float, float]:
    from ..core.aerodynamics import bias_torque_per_pa_m3    # N_02 + N_L2 L^2 (Eqs. 8-9) + the boom-law terms
    return float(bias_torque_per_pa_m3(params, L_m)[1]), float(params["aero_NJ_m3_rad"][4])   # N_B2, N_J22 (Eq. 10)


def equilibrium_pitch_instantaneous_rad(M_rad: np.ndarray, a_m: float, e: float, params: Mapping[str, Any],
                                        L_m: float | None = None,
                                        density_kg_m3: Callable[[np.ndarray], np.ndarray] | None = None,
                                        Ixz_kg_m2: float | None = None) -> np.ndarray:
    """Instantaneous pitch equilibrium over an orbit, Eqs. 16-17 (pitch row) with the terms of Eq. 19.

        theta_e = [T_g0 + P_d (N_02 + N_L2 L^2) + P_d N_J22 theta* - p0] / p               (Eq. 16)
        p = K - T_ga - P_d N_J22                                                           (Eq. 17)

    Misprint: Eq. 16 as printed has ``+ N_J Phi*`` outside the bracket multiplied by P_d; setting the
    rates and accelerations of Eq. 15 to zero gives P_d N_J Phi* (used here). M_rad the mean anomaly
    (array), a_m semi-major axis, e eccentricity, L_m trim boom length (default: the configured initial
    length). Returns theta_e, rad (large where p passes through zero: the seed's Figs. 4-5 breaks).
    """
    L = float(params["trim_boom_length_initial_m"]) if L_m is None else float(L_m)
    t = pitch_terms_eq19(M_rad, a_m, e, params, density_kg_m3, Ixz_kg_m2)
    N_B2, N_J22 = _aero_pitch(params, L)
    p = t.K_Nm - t.T_ga_Nm_rad - t.P_d_Pa * N_J22                                        # Eq. 17
    num = t.T_g0_Nm + t.P_d_Pa * N_B2 + t.P_d_Pa * N_J22 * t.theta_star_rad - t.p0_Nm    # Eq. 16
    return num / p


# ---------------------------------------------------------------- integral pitch equilibrium: Eqs. 20-25
def bessel_series_K1_K2(K0: float, n_terms_K1: int = 3, n_terms_K2: int = 2) -> tuple[float, float]:
    """K1 = 1 + K0^2/4 + K0^4/64 + ... (Eq. 24), K2 = K0/2 + K0^3/16 + ... (Eq. 25), first n terms of each
    (default: the terms the seed prints, three and two).

    The series are those of the modified Bessel functions I0(K0) and I1(K0): general terms
    (K0/2)^(2k) / (k!)^2 and (K0/2)^(2k+1) / (k! (k+1)!). The seed prints the first three and two terms.
    """
    K1 = sum((K0 / 2.0) ** (2 * k) / math.factorial(k) ** 2 for k in range(n_terms_K1))                   # Eq. 24
    K2 = sum((K0 / 2.0) ** (2 * k + 1) / (math.factorial(k) * math.factorial(k + 1))
             for k in range(n_terms_K2))                                                                   # Eq. 25
    return K1, K2


def _rho0_K0(a_m: float, e: float, params: Mapping[str, Any]) -> tuple[float, float]:
    k = float(params["atmosphere_density_k_kg_m3"]) * float(params["atmosphere_density_scale"])
    H_km = float(params["atmosphere_scale_height_km"])
    a_km = a_m / 1e3
    rho0 = k * math.exp(-(a_km - float(params["earth_radius_km"])) / H_km)      # Eq. 22
    K0 = a_km * e / H_km                                                        # Eq. 22
    return rho0, K0


def equilibrium_pitch_integral_series_rad(a_m: float, e: float, params: Mapping[str, Any],
                                          L_m: float | None = None, Ixz_kg_m2: float | None = None,
                                          n_terms: tuple[int, int] = (3, 2)) -> float:
    """Integral pitch equilibrium angle, Eq. 23 with the K1, K2 series of Eqs. 24-25.

        theta_e = [6 Ixz / (a(1-e^2))^2 + Q rho0 N_B2] / [6 (Ixx - Izz) / (a(1-e^2))^2 - Q rho0 N_J22]
        Q = (1 + e^2) K1 + 2 e K2                                                           (Eq. 23)

    It is the pitch angle at which Eq. 20 (no net angular momentum change over one orbit) holds, with the
    seed's approximations: angular velocity constant over the orbit (dt = df / w0), V_d^2 = V_sc^2,
    rho = rho0 exp(K0 cos f) (Eqs. 21-22, first order in e). Derivation check (ours): the orbit integral of
    P_d is pi rho0 mu / (a(1-e^2)) Q and that of 3 w0^2 (1 + 3e cos f)/(1-e^2)^3 is 6 pi w0^2 / (1-e^2)^3;
    dividing by pi mu / (a (1-e^2)) gives Eq. 23 exactly. theta* drops out (odd in f). Returns rad.
    """
    L = float(params["trim_boom_length_initial_m"]) if L_m is None else float(L_m)
    Ixx, _, Izz, _, Ixz_p, _ = _inertia(params)
    Ixz = Ixz_p if Ixz_kg_m2 is None else float(Ixz_kg_m2)
    rho0, K0 = _rho0_K0(a_m, e, params)
    K1, K2 = bessel_series_K1_K2(K0, *n_terms)                                   # Eqs. 24-25
    Q = (1.0 + e * e) * K1 + 2.0 * e * K2                                        # Eq. 23
    N_B2, N_J22 = _aero_pitch(params, L)
    p2 = (a_m * (1.0 - e * e)) ** 2
    return (6.0 * Ixz / p2 + Q * rho0 * N_B2) / (6.0 * (Ixx - Izz) / p2 - Q * rho0 * N_J22)   # Eq. 23


def eq23_denominator(a_m: float, e: float, params: Mapping[str, Any], n_terms: int = 12) -> float:
    """Denominator of Eq. 23, 1/m^2-scaled: 6 (Ixx - Izz)/(a(1-e^2))^2 - Q rho0 N_J22. Its zero is the seed's
    singularity (attitude-dependent aero and gravity-gradient pitch stiffness equal and opposite)."""
    Ixx, _, Izz, *_ = _inertia(params)
    rho0, K0 = _rho0_K0(a_m, e, params)
    K1, K2 = bessel_series_K1_K2(K0, n_terms, n_terms)
    Q = (1.0 + e * e) * K1 + 2.0 * e * K2
    N_J22 = float(params["aero_NJ_m3_rad"][4])                                   # Eq. 10
    return 6.0 * (Ixx - Izz) / (a_m * (1.0 - e * e)) ** 2 - Q * rho0 * N_J22


def equilibrium_pitch_integral_quad_rad(a_m: float, e: float, params: Mapping[str, Any],
                                        L_m: float | None = None, Ixz_kg_m2: float | None = None) -> float:
    """Eq. 20 integrated numerically (scipy quad over f in [0, 2 pi]) under the SAME approximations as
    Eq. 23 (dt = df / w0, V_d^2 = V_sc^2 = mu (1 + 2 e cos f + e^2) / (a (1 - e^2)), rho = rho0 exp(K0 cos f)
    with the exponential NOT expanded). Eq. 20 is linear in theta_e: theta_e = -I(0) / (I(1) - I(0)) where
    I(theta) is the orbit integral. Checks the K1, K2 series of Eqs. 24-25. Returns rad."""
    L = float(params["trim_boom_length_initial_m"]) if L_m is None else float(L_m)
    Ixx, _, Izz, _, Ixz_p, _ = _inertia(params)
    Ixz = Ixz_p if Ixz_kg_m2 is None else float(Ixz_kg_m2)
    mu = _mu_m3_s2(params)
    w0 = float(orbit_rate_rad_s(a_m, mu))
    rho0, K0 = _rho0_K0(a_m, e, params)
    N_B2, N_J22 = _aero_pitch(params, L)

    def integral(theta: float) -> float:
        def integrand(f: float) -> float:
            P_d = 0.5 * rho0 * math.exp(K0 * math.cos(f)) * mu * (1 + 2 * e * math.cos(f) + e * e) / (a_m * (1 - e * e))
            gg = 3 * w0 ** 2 * (1 + 3 * e * math.cos(f)) / (1 - e * e) ** 3 * (-Ixz + (Ixx - Izz) * theta)
            return (P_d * (N_B2 + N_J22 * theta) - gg) / w0                                    # Eq. 20
        return integrate.quad(integrand, 0.0, 2 * math.pi, epsabs=0.0, epsrel=1e-13, limit=200)[0]

    I0, I1 = integral(0.0), integral(1.0)
    return -I0 / (I1 - I0)


def equilibrium_pitch_integral_exact_quad_rad(a_m: float, e: float, params: Mapping[str, Any],
                                              L_m: float | None = None, Ixz_kg_m2: float | None = None,
                                              density_kg_m3: Callable[[np.ndarray], np.ndarray] | None = None
                                              ) -> float:
    """Eq. 20 integrated over TIME without the seed's approximations: dt = df / f'(f) (Kepler), the exact
    density law at h = r - r_e (Eq. 2, not expanded in e), V^2 from vis-viva, the exact gravity-gradient
    factor 3 mu / r^3, and theta* (Eq. 13) kept. Shows the size of the seed's simplifications. Returns rad."""
    L = float(params["trim_boom_length_initial_m"]) if L_m is None else float(L_m)
    Ixx, _, Izz, _, Ixz_p, _ = _inertia(params)
    Ixz = Ixz_p if Ixz_kg_m2 is None else float(Ixz_kg_m2)
    mu = _mu_m3_s2(params)
    w0 = float(orbit_rate_rad_s(a_m, mu))
    dens = _density_fn(params, density_kg_m3)
    N_B2, N_J22 = _aero_pitch(params, L)
    Re_km = float(params["earth_radius_km"])

    def integral(theta: float) -> float:
        def integrand(f: float) -> float:
            r = a_m * (1 - e * e) / (1 + e * math.cos(f))
            rho = float(dens(np.array([r / 1e3 - Re_km]))[0])
            P_d = 0.5 * rho * mu * (2 / r - 1 / a_m)
            th_star = -e * math.sin(f) / (1 + e * math.cos(f))                                 # Eq. 13
            gg = 3 * mu / r ** 3 * (-Ixz + (Ixx - Izz) * theta)
            fd = w0 * (1 + e * math.cos(f)) ** 2 / (1 - e * e) ** 1.5
            return (P_d * (N_B2 + N_J22 * (theta + th_star)) - gg) / fd                        # Eq. 20
        return integrate.quad(integrand, 0.0, 2 * math.pi, epsabs=0.0, epsrel=1e-12, limit=200)[0]

    I0, I1 = integral(0.0), integral(1.0)
    return -I0 / (I1 - I0)


def singularity_density_kg_m3(params: Mapping[str, Any], a_m: float) -> float:
    """Density at which the aero pitch stiffness P_d |N_J22| equals the gravity-gradient destabilizing
    stiffness 3 w0^2 (Izz - Ixx) in a circular orbit of radius a (the reference sheet's criterion; the zero of
    Eq. 23's denominator with e = 0): rho = 6 (Izz - Ixx) / (a^2 |N_J22|) (P_d = rho mu / (2 a)), kg/m^3."""
    Ixx, _, Izz, *_ = _inertia(params)
    _, N_J22 = _aero_pitch(params, 0.0)
    return 6.0 * (Izz - Ixx) / (a_m ** 2 * abs(N_J22))


# ------------------------------------------------------------ roll-yaw closed form: Eqs. 27-37
@dataclass(frozen=True)
class RollYawCoefficients:
    """Coefficients of Eqs. 29-30 (all rad/s except psi_c, rad), in the seed's notation."""

    w0: float
    eps1: float
    eps2: float
    G: float
    A: float
    a: float
    psi_c: float
    incl_rad: float

    @property
    def omega3(self) -> float:
        """Eq. 37: omega_3 = sqrt((w0 + eps1)(w0 - eps2)), rad/s."""
        return math.sqrt((self.w0 + self.eps1) * (self.w0 - self.eps2))                 # Eq. 37

    @property
    def P(self) -> float:
        """Eq. 35: P = eps2 psi_c / (omega_3^2 - w0^2), s."""
        return self.eps2 * self.psi_c / (self.omega3 ** 2 - self.w0 ** 2)               # Eq. 35

    @property
    def delta_f(self) -> float:
        """Eq. 36: delta_f = P {w0 + (eps1 - eps2)/4}, rad: the declination offset of the motion's centre."""
        return self.P * (self.w0 + (self.eps1 - self.eps2) / 4.0)                        # Eq. 36

    @property
    def long_period_s(self) -> float:
        """Period of the slow (counterclockwise for omega_3 > w0) motion, 2 pi / |omega_3 - w0|, s."""
        return 2.0 * math.pi / abs(self.omega3 - self.w0)


def rollyaw_coefficients(params: Mapping[str, Any], L_m: float, P_d_Pa: float, w0_rad_s: float,
                         psi_star_amplitude_rad: float, incl_rad: float) -> RollYawCoefficients:
    """Coefficients of Eqs. 29-30 for our conventions, from Eqs. 27-28 (gyroscope approximation).

    Eqs. 27-28 as printed, with the seed's h_w = -H (H = h_wheel + Iyy w0 > 0, our derivation from the
    nonlinear equations; see module docstring):
        H (psi' + w0 phi) = T_g01 + T_gg11 phi                                              (Eq. 27)
        -H (phi' - w0 psi) = P_d [N_03 + N_L3 L^2 + N_J33 (psi + psi*)] + T_ga31 phi         (Eq. 28)
    with (circular orbit, full inertia tensor, our gravity-gradient linearization)
        T_g01 = -3 w0^2 Iyz,  T_gg11 = 3 w0^2 (Izz - Iyy),  T_ga31 = -3 w0^2 Ixz.
    Divided through, they take the printed form of Eqs. 29-30,
        phi' - (w0 - eps2) psi + a phi = eps2 psi_c cos w0 t + A                              (Eq. 29)
        psi' + (w0 + eps1) phi = G                                                          (Eq. 30)
    with eps1 = -T_gg11 / H, G = T_g01 / H (Eq. 30's definitions with h_w = -H), and
    eps2 = P_d N_J33 / H, a = T_ga31 / H, A = -P_d (N_03 + N_L3 L^2) / H and psi_c = -psi*_amplitude.
    The seed's printed definitions (eps2 = P_d N_J33 / h_w, a = T_ga31 / h_w, A = P_d (..) / h_w) would need
    h_w = +H in Eq. 29 but h_w = -H in Eq. 30: the printed signs of Eqs. 27-30 are not mutually consistent.
    We keep the printed FORM of Eqs. 29-37 and take the signs from the physics, checked against the
    nonlinear simulation. psi*_amplitude: psi* at the ascending node (Eq. 14 amplitude, sign from the
    env's exact wind angles), so psi* = psi*_amplitude cos(w0 t) with t from the ascending node.
    """
    _, Iyy, Izz, _, Ixz, Iyz = _inertia(params)
    H = wheel_momentum_Nms(params) + Iyy * w0_rad_s
    w0 = w0_rad_s
    from ..core.aerodynamics import bias_torque_per_pa_m3    # N_03 + N_L3 L^2 (Eqs. 8-9) + the boom-law terms
    T_g01 = -3.0 * w0 ** 2 * Iyz
    T_gg11 = 3.0 * w0 ** 2 * (Izz - Iyy)
    T_ga31 = -3.0 * w0 ** 2 * Ixz
    return RollYawCoefficients(
        w0=w0,
        eps1=-T_gg11 / H,                                                       # Eq. 30 (eps1)
        eps2=P_d_Pa * float(params["aero_NJ_m3_rad"][8]) / H,                   # Eq. 29 (eps2)
        G=T_g01 / H,                                                            # Eq. 30 (G)
        A=-P_d_Pa * float(bias_torque_per_pa_m3(params, L_m)[2]) / H,           # Eq. 29 (A)
        a=T_ga31 / H,                                                           # Eq. 29 (a)
        psi_c=-psi_star_amplitude_rad,                                          # Eq. 29 (psi_c)
        incl_rad=incl_rad)


def rollyaw_eqs29_30_rhs(t: float, y: np.ndarray, c: RollYawCoefficients) -> np.ndarray:
    """Right-hand side of Eqs. 29-30 in y = [phi, psi] (for scipy solve_ivp)."""
    phi, psi = y
    dphi = (c.w0 - c.eps2) * psi - c.a * phi + c.eps2 * c.psi_c * math.cos(c.w0 * t) + c.A   # Eq. 29
    dpsi = c.G - (c.w0 + c.eps1) * phi                                                        # Eq. 30
    return np.array([dphi, dpsi])


def rollyaw_closed_form_seed(t_s: np.ndarray, c: RollYawCoefficients, phi0: float, psi0: float
                             ) -> tuple[np.ndarray, np.ndarray]:
    """The seed's closed-form roll-yaw motion as relative right ascension and declination, Eqs. 33-37.

    t from the ascending node of a circular orbit (beta = w0 t). Returns (alpha, delta), rad. The seed's
    solution is approximate: it writes the constant parts as G/omega_3 and A/omega_3 (exact: G/(w0 + eps1)
    and -A/(w0 - eps2)), keeps only the (omega_3 - w0) beat of the homogeneous motion, and splits the
    super-rotation response symmetrically ((eps1 - eps2)/4 where the exact particular solution has
    eps1/2), and writes the forced terms without the damping a (valid for a << |omega_3 - w0|). Its error
    is of order (|eps1| + |eps2|) / w0 + a / |omega_3 - w0| of the amplitude (test/paper/test_equations.py). See
    ``rollyaw_linear_exact`` for the exact solution of Eqs. 29-30.
    """
    t = np.asarray(t_s, dtype=float)
    w0, w3, P, G, A = c.w0, c.omega3, c.P, c.G, c.A
    si = math.sin(c.incl_rad)
    damp = np.exp(-c.a / 2.0 * t)
    beat = (w3 - w0) * t
    q = (c.eps1 - c.eps2) / 4.0
    alpha = damp / si * ((phi0 - G / w3) * np.cos(beat) + (psi0 + A / w3 + P * w3) * np.sin(beat)) \
        + 1.0 / si * ((G / w3) * np.cos(w0 * t) + (A / w3) * np.sin(w0 * t) + P * q * np.sin(2 * w0 * t))  # Eq. 33
    delta = damp * ((phi0 - G / w3) * np.sin(beat) - (psi0 + A / w3 + P * w3) * np.cos(beat)) \
        + c.delta_f - (G / w3) * np.sin(w0 * t) + (A / w3) * np.cos(w0 * t) - P * q * np.cos(2 * w0 * t)   # Eq. 34
    return alpha, delta


def rollyaw_linear_exact(t_s: np.ndarray, c: RollYawCoefficients, phi0: float, psi0: float
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Exact solution of the linear Eqs. 29-30 (our closed form, not the seed's): y = [phi, psi],
    y' = M y + b + u cos(w0 t), solved as y = expm(M t)(y0 - y_p(0)) + y_p(t) with the constant particular
    solution -M^-1 b and the harmonic one (U cos w0 t + V sin w0 t; w0 V = M U + u, -w0 U = M V).
    Returns (phi, psi), rad."""
    t = np.asarray(t_s, dtype=float)
    M = np.array([[-c.a, c.w0 - c.eps2], [-(c.w0 + c.eps1), 0.0]])       # Eqs. 29-30
    b = np.array([c.A, c.G])
    u = np.array([c.eps2 * c.psi_c, 0.0])
    y_const = -np.linalg.solve(M, b)
    # harmonic: [M, -w0 I; w0 I, M] [U; V] = [-u; 0]  (from w0 V - M U = u and -w0 U - M V = 0)
    big = np.block([[M, -c.w0 * np.eye(2)], [c.w0 * np.eye(2), M]])
    UV = np.linalg.solve(big, np.concatenate([-u, np.zeros(2)]))
    U, V = UV[:2], UV[2:]
    y0 = np.array([phi0, psi0])
    d0 = y0 - y_const - U
    lam, vec = np.linalg.eig(M)
    coef = np.linalg.solve(vec, d0.astype(complex))
    hom = (vec[None, :, :] * (coef[None, None, :] * np.exp(lam[None, None, :] * t[:, None, None]))).sum(axis=2).real
    y = hom + y_const[None, :] + np.cos(c.w0 * t)[:, None] * U[None, :] + np.sin(c.w0 * t)[:, None] * V[None, :]
    return y[:, 0], y[:, 1]


# --------------------------------------------------------------------------- trim, psi* ratio, super-rotation
def trim_boom_length_m(params: Mapping[str, Any]) -> float:
    """Boom length at which the yaw bias aerodynamic torque vanishes: N_03 + N_L3 L^2 = 0 (Eqs. 8-9, the
    seed's control philosophy after Eq. 28): L = sqrt(-N_03 / N_L3), m."""
    N03 = float(params["aero_N0_m3"][2])
    NL3 = float(params["aero_NL_m"][2])
    if N03 * NL3 >= 0:
        raise ValueError("aero_N0_m3[2] and aero_NL_m[2] must have opposite signs for a trim length to exist")
    return math.sqrt(-N03 / NL3)                                                   # Eqs. 8-9


def psi_star_circular_rad(h_km: float, params: Mapping[str, Any]) -> float:
    """Eq. 14 amplitude for a circular orbit (e = 0): psi* = (omega_a / w0) sin i at the nodes, with
    omega_a from Eq. 1 (the env's ``king_hele_rev_day``) and w0 the mean motion at radius r_e + h."""
    wa_rad_s = float(_king_hele_rev_day(np.array([h_km]), params)[0]) * 2 * math.pi / 86400.0
    a_m = (float(params["earth_radius_km"]) + h_km) * 1e3
    w0 = float(orbit_rate_rad_s(a_m, _mu_m3_s2(params)))
    return wa_rad_s / w0 * math.sin(math.radians(float(params["orbit_inclination_deg"])))   # Eq. 14


def psi_star_ratio(h1_km: float, h2_km: float, params: Mapping[str, Any]) -> float:
    """psi*(h1) / psi*(h2) for circular orbits (Eq. 14 with Eq. 1)."""
    return psi_star_circular_rad(h1_km, params) / psi_star_circular_rad(h2_km, params)


def superrotation_profile(params: Mapping[str, Any], h_lo_km: float = 150.0, h_hi_km: float = 560.0,
                          step_km: float = 0.01) -> dict[str, float]:
    """Eq. 1 scanned on a fine grid: the altitude of the peak rotation rate and the highest altitude at
    which the atmosphere rotates faster than the Earth (Lambda > 1, via the env's rotation ratio)."""
    from ..core import atmosphere

    h = np.arange(h_lo_km, h_hi_km + step_km / 2, step_km)
    w = _king_hele_rev_day(h, params)                                                 # Eq. 1
    lam = np.asarray(atmosphere.king_hele_lambda(h, *atmosphere.king_hele_tuple(params),
                                                 float(params["earth_rate_rad_s"])), dtype=float)
    i_pk = int(np.argmax(w))
    above = np.nonzero(lam > 1.0)[0]
    return {"peak_altitude_km": float(h[i_pk]), "peak_rev_day": float(w[i_pk]),
            "peak_lambda": float(lam[i_pk]),
            "superrotation_top_km": float(h[above.max()]) if above.size else float("nan"),
            "rev_day_at_413_km": float(_king_hele_rev_day(np.array([413.0]), params)[0])}


def _king_hele_rev_day(h_km: np.ndarray, params: Mapping[str, Any]) -> np.ndarray:
    """Eq. 1 (the env's implementation), rev/day."""
    from ..core import atmosphere

    return np.asarray(atmosphere.king_hele_rev_day(h_km, *atmosphere.king_hele_tuple(params)), dtype=float)
