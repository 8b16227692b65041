"""Orbit: Kepler motion with J2 secular drift, drag decay of the mean elements, GMST, Sun, eclipses.

Frames: N inertial (ECI, x to the vernal equinox, z to the north pole), see ``core/frames.py``.
Units: SI (m, s, rad) unless a name says otherwise.

Sources
- Kepler's equation, perifocal position/velocity: Vallado, *Fundamentals of Astrodynamics and Applications*
  (4th ed.), Algorithms 2 and 10; Curtis, *Orbital Mechanics for Engineering Students*, (3.14), (4.37).
- J2 secular rates of the node, the argument of perigee and the mean anomaly: Vallado (9-41).
- Drag decay of a and e: the Gauss planetary equations with a purely tangential drag acceleration
  a_T = -1/2 rho (Cd A/m) v^2, averaged over one orbit in the eccentric anomaly (King-Hele, *Theory of
  Satellite Orbits in an Atmosphere*, ch. 4, the same averaging without his series expansion), with the
  seed's Eq. 2 density. Atmospheric rotation is neglected in the decay (it changes the drag by ~ (1 - Lambda
  omega_E r cos i / v)^2, about 1% here).
- GMST: IAU 1982 (Aoki et al. 1982; Vallado (3-47)), with UT1 = UTC.
- Sun: the Astronomical Almanac's low-precision formulae (accuracy ~0.01 deg, 1950-2050).
- Eclipse: cylindrical Earth shadow (Vallado, Algorithm 34 "SHADOW", umbra = penumbra = cylinder).

The elements from config are taken as MEAN elements: ``propagate`` moves them by the secular rates and
evaluates two-body positions (no short-period J2 terms, which are ~1 km here). ``v_N_m_s`` is the exact
time derivative of that position (Kepler velocity plus the slow rotation of the orbit plane and the line of
apsides), so r and v are consistent for attitude work.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import datetime, timedelta, timezone
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from .atmosphere import density_exponential
from .errors import MagsatError

__all__ = [
    "OrbitElements", "elements_from_params", "kepler_E", "solve_kepler", "true_anomaly",
    "true_anomaly_exact", "true_anomaly_eq18", "j2_secular_rates", "propagate", "propagate_kernel",
    "elements_to_rv", "rv_to_elements", "MeanElementsHistory", "mean_elements_history", "drag_decay_rates",
    "MissionReplay", "mission_replay", "Reentry", "ReentryError", "reentry", "julian_date", "gmst_rad", "sun_unit_N", "in_eclipse_cylindrical",
    "period_s",
]

_TWO_PI = 2.0 * math.pi
_DAY_S = 86400.0


@dataclass(frozen=True)
class OrbitElements:
    """Mean Keplerian elements at ``epoch`` plus the Earth constants they go with."""
    a_m: float
    e: float
    i_rad: float
    raan_rad: float
    argp_rad: float
    M0_rad: float
    epoch: datetime
    mu_m3_s2: float
    j2: float
    earth_radius_m: float


def elements_from_params(params: Any) -> OrbitElements:
    """a, e from the perigee/apogee altitudes over a spherical Earth (r_p = R_e + h_p, r_a = R_e + h_a)."""
    re_m = params["earth_radius_km"] * 1e3
    rp = re_m + params["orbit_perigee_altitude_km"] * 1e3
    ra = re_m + params["orbit_apogee_altitude_km"] * 1e3
    return OrbitElements(
        a_m=0.5 * (rp + ra), e=(ra - rp) / (ra + rp),
        i_rad=math.radians(params["orbit_inclination_deg"]), raan_rad=math.radians(params["orbit_raan_deg"]),
        argp_rad=math.radians(params["orbit_arg_perigee_deg"]),
        M0_rad=math.radians(params["orbit_mean_anomaly_deg"]), epoch=params.epoch,
        mu_m3_s2=params["earth_mu_km3_s2"] * 1e9, j2=params["earth_j2"] if params["orbit_j2_enabled"] else 0.0,
        earth_radius_m=re_m)


def period_s(a_m: float, mu_m3_s2: float) -> float:
    """Two-body period 2 pi sqrt(a^3/mu)."""
    return _TWO_PI * math.sqrt(a_m ** 3 / mu_m3_s2)


# ------------------------------------------------------------------------------------------- Kepler
@njit(cache=True)
def kepler_E(M: float, e: float) -> float:
    """Eccentric anomaly from mean anomaly, Kepler's equation M = E - e sin E, Newton to 1e-15 rad (e < 1)."""
    Mw = M - 2.0 * math.pi * math.floor(M / (2.0 * math.pi))
    E = Mw + e * math.sin(Mw) if e < 0.8 else math.pi
    for _ in range(60):
        dE = (E - e * math.sin(E) - Mw) / (1.0 - e * math.cos(E))
        E -= dE
        if abs(dE) < 1e-15:
            break
    return E + (M - Mw)


@njit(cache=True)
def _kepler_E_array(M: np.ndarray, e: np.ndarray) -> np.ndarray:
    out = np.empty(M.shape[0])
    for k in range(M.shape[0]):
        out[k] = kepler_E(M[k], e[k])
    return out


def solve_kepler(M: Any, e: Any) -> np.ndarray:
    """Vectorised exact Kepler solve; M (rad) and e broadcast together."""
    Mb, eb = np.broadcast_arrays(np.asarray(M, dtype=np.float64), np.asarray(e, dtype=np.float64))
    return _kepler_E_array(np.ascontiguousarray(Mb.ravel()), np.ascontiguousarray(eb.ravel())).reshape(Mb.shape)


@njit(cache=True)
def true_anomaly(E: float, e: float) -> float:
    """True anomaly from eccentric anomaly, same revolution count as E: f = E + 2 atan2(b sin E, 1 - b cos E),
    b = e / (1 + sqrt(1 - e^2)) (Broucke & Cefola 1973; equivalent to Vallado (2-14) modulo 2 pi)."""
    b = e / (1.0 + math.sqrt(1.0 - e * e))
    return E + 2.0 * math.atan2(b * math.sin(E), 1.0 - b * math.cos(E))


def true_anomaly_exact(M: Any, e: Any) -> np.ndarray:
    """Exact true anomaly from the mean anomaly (Kepler solve), vectorised."""
    E = solve_kepler(M, e)
    eb = np.broadcast_to(np.asarray(e, dtype=np.float64), E.shape)
    b = eb / (1.0 + np.sqrt(1.0 - eb * eb))
    return E + 2.0 * np.arctan2(b * np.sin(E), 1.0 - b * np.cos(E))


def true_anomaly_eq18(M: Any, e: Any) -> np.ndarray:
    """Seed Eq. 18: f ~ M + 2 e sin M + (5/4) e^2 sin 2M (error O(e^3))."""
    M = np.asarray(M, dtype=np.float64)
    return M + 2.0 * e * np.sin(M) + 1.25 * e * e * np.sin(2.0 * M)


# ------------------------------------------------------------------------------------------- J2
def j2_secular_rates(a_m: Any, e: Any, i_rad: Any, mu_m3_s2: float, j2: float,
                     earth_radius_m: float) -> tuple[Any, Any, Any]:
    """Secular J2 rates (Vallado (9-41)), rad/s: (RAAN dot, argp dot, extra mean-anomaly rate).

    RAAN' = -3/2 n J2 (R/p)^2 cos i;  argp' = 3/4 n J2 (R/p)^2 (4 - 5 sin^2 i);
    M' - n = 3/4 n J2 (R/p)^2 sqrt(1 - e^2) (2 - 3 sin^2 i),  n = sqrt(mu/a^3), p = a (1 - e^2).
    """
    n = np.sqrt(mu_m3_s2 / np.asarray(a_m, dtype=np.float64) ** 3)
    p = a_m * (1.0 - e * e)
    k = n * j2 * (earth_radius_m / p) ** 2
    s2 = np.sin(i_rad) ** 2
    return -1.5 * k * np.cos(i_rad), 0.75 * k * (4.0 - 5.0 * s2), 0.75 * k * np.sqrt(1.0 - e * e) * (2.0 - 3.0 * s2)


# ------------------------------------------------------------------------------------------- r, v
@njit(cache=True)
def elements_to_rv(a: float, e: float, i: float, raan: float, argp: float, M: float, mu: float,
                   M_dot: float, raan_dot: float, argp_dot: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Position (m), velocity (m/s) in N and true anomaly (rad) from elements and their rates.

    The velocity is d r/dt of the drifting ellipse: the perifocal Kepler velocity scaled by M_dot / n, plus
    raan_dot z_N x r plus argp_dot h_hat x r (rates in rad/s).
    """
    E = kepler_E(M, e)
    cE = math.cos(E)
    sE = math.sin(E)
    b = math.sqrt(1.0 - e * e)
    xp = a * (cE - e)
    yp = a * b * sE
    Edot = M_dot / (1.0 - e * cE)
    vxp = -a * sE * Edot
    vyp = a * b * cE * Edot
    cO = math.cos(raan)
    sO = math.sin(raan)
    ci = math.cos(i)
    si = math.sin(i)
    cw = math.cos(argp)
    sw = math.sin(argp)
    # columns P, Q, W of R3(raan) R1(i) R3(argp)
    Px = cO * cw - sO * sw * ci
    Py = sO * cw + cO * sw * ci
    Pz = sw * si
    Qx = -cO * sw - sO * cw * ci
    Qy = -sO * sw + cO * cw * ci
    Qz = cw * si
    Wx = sO * si
    Wy = -cO * si
    Wz = ci
    r = np.empty(3)
    v = np.empty(3)
    r[0] = Px * xp + Qx * yp
    r[1] = Py * xp + Qy * yp
    r[2] = Pz * xp + Qz * yp
    v[0] = Px * vxp + Qx * vyp + raan_dot * (-r[1]) + argp_dot * (Wy * r[2] - Wz * r[1])
    v[1] = Py * vxp + Qy * vyp + raan_dot * r[0] + argp_dot * (Wz * r[0] - Wx * r[2])
    v[2] = Pz * vxp + Qz * vyp + argp_dot * (Wx * r[1] - Wy * r[0])
    return r, v, true_anomaly(E, e)


@njit(cache=True)
def propagate_kernel(t_s: float, a_m: float, e: float, i: float, raan0: float, argp0: float, M0: float,
                     raan_dot: float, argp_dot: float, M_dot: float, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """r_N (m), v_N (m/s) at t_s for secularly drifting mean elements (rates in rad/s; M_dot is the total
    mean-anomaly rate n + J2 term)."""
    r, v, _f = elements_to_rv(a_m, e, i, raan0 + raan_dot * t_s, argp0 + argp_dot * t_s, M0 + M_dot * t_s,
                              mu, M_dot, raan_dot, argp_dot)
    return r, v


@njit(cache=True)
def _rv_arrays(a: np.ndarray, e: np.ndarray, i: np.ndarray, raan: np.ndarray, argp: np.ndarray,
               M: np.ndarray, mu: float, M_dot: np.ndarray, raan_dot: np.ndarray,
               argp_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    T = a.shape[0]
    r = np.empty((T, 3))
    v = np.empty((T, 3))
    f = np.empty(T)
    for k in range(T):
        rk, vk, fk = elements_to_rv(a[k], e[k], i[k], raan[k], argp[k], M[k], mu, M_dot[k], raan_dot[k],
                                    argp_dot[k])
        r[k] = rk
        v[k] = vk
        f[k] = fk
    return r, v, f


def propagate(elements: OrbitElements, t_s: Any, j2: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised: r_N_m (T,3), v_N_m_s (T,3) at t_s (s since the epoch); J2 secular drift if ``j2``."""
    t = np.atleast_1d(np.asarray(t_s, dtype=np.float64))
    el = elements
    n = math.sqrt(el.mu_m3_s2 / el.a_m ** 3)
    if j2 and el.j2 != 0.0:
        wd, pd, md = (float(x) for x in j2_secular_rates(el.a_m, el.e, el.i_rad, el.mu_m3_s2, el.j2,
                                                         el.earth_radius_m))
    else:
        wd = pd = md = 0.0
    ones = np.ones_like(t)
    r, v, _f = _rv_arrays(el.a_m * ones, el.e * ones, el.i_rad * ones, el.raan_rad + wd * t,
                          el.argp_rad + pd * t, el.M0_rad + (n + md) * t, el.mu_m3_s2, (n + md) * ones,
                          wd * ones, pd * ones)
    return r, v


def rv_to_elements(r_m: np.ndarray, v_m_s: np.ndarray, mu_m3_s2: float) -> dict[str, np.ndarray]:
    """Osculating elements from r, v (Vallado Algorithm 9), vectorised over a leading axis."""
    r = np.atleast_2d(r_m)
    v = np.atleast_2d(v_m_s)
    rn = np.linalg.norm(r, axis=1)
    h = np.cross(r, v)
    hn = np.linalg.norm(h, axis=1)
    nvec = np.cross(np.array([0.0, 0.0, 1.0]), h)
    nn = np.linalg.norm(nvec, axis=1)
    evec = np.cross(v, h) / mu_m3_s2 - r / rn[:, None]
    e = np.linalg.norm(evec, axis=1)
    energy = 0.5 * np.sum(v * v, axis=1) - mu_m3_s2 / rn
    a = -mu_m3_s2 / (2.0 * energy)
    i = np.arccos(np.clip(h[:, 2] / hn, -1.0, 1.0))
    raan = np.mod(np.arctan2(nvec[:, 1], nvec[:, 0]), _TWO_PI)
    argp = np.arccos(np.clip(np.sum(nvec * evec, axis=1) / (nn * e), -1.0, 1.0))
    argp = np.where(evec[:, 2] < 0.0, _TWO_PI - argp, argp)
    u = np.arccos(np.clip(np.sum(nvec * r, axis=1) / (nn * rn), -1.0, 1.0))
    u = np.where(r[:, 2] < 0.0, _TWO_PI - u, u)
    return {"a_m": a, "e": e, "i_rad": i, "raan_rad": raan, "argp_rad": argp, "arg_latitude_rad": u,
            "h_m2_s": hn, "energy_J_kg": energy}


# ------------------------------------------------------------------------------------------- drag decay
_NQ = 96  # quadrature nodes in E per orbit: the integrand is periodic and smooth, so the trapezoid rule is
_EQ = np.linspace(0.0, _TWO_PI, _NQ, endpoint=False)  # spectrally accurate (K0 = ae/H ~ 1.6 here)
_CEQ = np.cos(_EQ)


def drag_decay_rates(a_m: float, e: float, cd_area_over_mass_m2_kg: float, mu_m3_s2: float,
                     earth_radius_m: float, k_kg_m3: float, scale_height_km: float,
                     density_scale: float = 1.0) -> tuple[float, float]:
    """Orbit-averaged (da/dt [m/s], de/dt [1/s]) for tangential drag with the seed's Eq. 2 density.

    Gauss: da/dt = 2 a^2 v a_T / mu, de/dt = 2 (e + cos f) a_T / v, a_T = -1/2 rho B v^2, B = Cd A/m;
    averaged over the mean anomaly, dM = (1 - e cos E) dE, with v^2 = mu/a (1 + e cos E)/(1 - e cos E) and
    e + cos f = (1 - e^2) cos E / (1 - e cos E).
    """
    e = max(e, 0.0)
    one_m = 1.0 - e * _CEQ
    r = a_m * one_m
    rho = density_scale * density_exponential((r - earth_radius_m) * 1e-3, k_kg_m3, scale_height_km)
    v = np.sqrt(mu_m3_s2 / a_m * (1.0 + e * _CEQ) / one_m)
    B = cd_area_over_mass_m2_kg
    da = -B * a_m * a_m / mu_m3_s2 * np.mean(rho * v ** 3 * one_m)
    de = -B * (1.0 - e * e) * np.mean(rho * v * _CEQ)
    return float(da), float(de)


class MeanElementsHistory(NamedTuple):
    t_s: np.ndarray
    a_m: np.ndarray
    e: np.ndarray
    i_rad: np.ndarray
    raan_rad: np.ndarray
    argp_rad: np.ndarray
    M_rad: np.ndarray
    mean_motion_rad_s: np.ndarray  # total mean-anomaly rate n + J2 term
    raan_dot_rad_s: np.ndarray
    argp_dot_rad_s: np.ndarray
    perigee_altitude_km: np.ndarray
    apogee_altitude_km: np.ndarray
    period_min: np.ndarray


def _decay_rhs_factory(params: Any, with_decay: bool):
    el = elements_from_params(params)
    mu, re_m, j2 = el.mu_m3_s2, el.earth_radius_m, el.j2
    B = params["orbit_cd_area_over_mass_m2_kg"]
    k = params["atmosphere_density_k_kg_m3"]
    H = params["atmosphere_scale_height_km"]
    s = params["atmosphere_density_scale"]

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        a, e = y[0], max(y[1], 0.0)
        if with_decay:
            da, de = drag_decay_rates(a, e, B, mu, re_m, k, H, s)
        else:
            da = de = 0.0
        wd, pd, md = j2_secular_rates(a, e, el.i_rad, mu, j2, re_m)
        return np.array([da, de, wd, pd, math.sqrt(mu / a ** 3) + md])
    return el, rhs


@dataclass(frozen=True)
class Reentry:
    """The end of the orbit: the mean altitude a - R_e falls to ``orbit_reentry_altitude_km``."""
    t_s: float            # s since epoch_utc
    utc: datetime
    altitude_km: float

    def line(self) -> str:
        """One line for a user: when and why the run ended."""
        return (f"reentry: the mean altitude fell to {self.altitude_km:g} km (orbit_reentry_altitude_km) on "
                f"{self.utc:%Y-%m-%d %H:%M} UTC, day {self.t_s / _DAY_S:.2f} after the epoch")


class ReentryError(MagsatError):
    """Mean elements were asked for after the reentry (the orbit no longer exists then)."""

    def __init__(self, event: Reentry, t_s: float) -> None:
        super().__init__(f"t = {t_s / _DAY_S:.2f} d is after the {event.line()}")
        self.event = event


def _reentry_event(el: OrbitElements, params: Any):
    h_stop_m = params["orbit_reentry_altitude_km"] * 1e3

    def event(_t: float, y: np.ndarray) -> float:
        return y[0] - el.earth_radius_m - h_stop_m
    event.terminal = True  # type: ignore[attr-defined]
    return event


class _DecaySolution(NamedTuple):
    sol: Any                  # scipy OdeSolution (dense output of DOP853) of [a, e, raan, argp, M] on [0, t_hi_s]
    t_hi_s: float
    reentry: Reentry | None   # the terminal event, if it fell within the integration


_DECAY_CACHE: dict[tuple[Any, ...], _DecaySolution] = {}
_DECAY_HORIZON_S = 420.0 * _DAY_S   # first integration span: the simulator's longest run plus margin


def _decay_solution(params: Any, t_needed_s: float) -> _DecaySolution:
    """One dense integration of the decaying mean elements from the epoch, shared by every chunk and run of the
    same orbit (each call used to integrate again from the epoch), extended if a later time is asked for."""
    el, rhs = _decay_rhs_factory(params, True)
    key = (el, params["orbit_cd_area_over_mass_m2_kg"], params["atmosphere_density_k_kg_m3"],
           params["atmosphere_scale_height_km"], params["atmosphere_density_scale"],
           params["orbit_reentry_altitude_km"])
    got = _DECAY_CACHE.get(key)
    if got is not None and (got.reentry is not None or got.t_hi_s >= t_needed_s):
        return got
    horizon = max(_DECAY_HORIZON_S, 1.5 * t_needed_s)
    y0 = np.array([el.a_m, el.e, el.raan_rad, el.argp_rad, el.M0_rad])
    sol = solve_ivp(rhs, (0.0, horizon), y0, method="DOP853", rtol=1e-11, atol=1e-9,
                    events=_reentry_event(el, params), dense_output=True)
    if sol.status == -1:
        raise RuntimeError(f"mean element integration failed: {sol.message}")
    event = None
    if sol.t_events[0].size:
        t_re = float(sol.t_events[0][0])
        event = Reentry(t_s=t_re, utc=el.epoch + timedelta(seconds=t_re),
                        altitude_km=float(params["orbit_reentry_altitude_km"]))
    if len(_DECAY_CACHE) >= 16:
        _DECAY_CACHE.pop(next(iter(_DECAY_CACHE)))
    got = _DECAY_CACHE[key] = _DecaySolution(sol.sol, float(sol.t[-1]), event)
    return got


def reentry(params: Any, horizon_s: float) -> Reentry | None:
    """The reentry within ``horizon_s`` seconds of the epoch, or None (drag decay off, or the orbit lasts longer).

    From the same integration as ``mean_elements_history``, so a run that stops before ``Reentry.t_s`` never asks
    it for a later time."""
    if not params["orbit_drag_decay_enabled"] or horizon_s <= 0.0:
        return None
    ev = _decay_solution(params, horizon_s).reentry
    return ev if ev is not None and ev.t_s <= horizon_s else None


def mean_elements_history(params: Any, t_s: Any, decay: bool | None = None) -> MeanElementsHistory:
    """Mean elements on ``t_s`` (s since epoch, increasing, t_s[0] >= 0): drag decay of a and e (if
    ``orbit_drag_decay_enabled``, or ``decay``) and J2 drift. With decay, integrated once from the epoch with
    scipy's solve_ivp (DOP853, dense output, cached per orbit); a time after the reentry (``reentry``) raises
    ``ReentryError`` naming its date. Without decay the elements drift at the constant J2 rates.
    Inclination is held constant (drag in a rotating atmosphere changes it by < 0.01 deg over the mission)."""
    t = np.atleast_1d(np.asarray(t_s, dtype=np.float64))
    with_decay = params["orbit_drag_decay_enabled"] if decay is None else decay
    el, rhs = _decay_rhs_factory(params, with_decay)
    y0 = np.array([el.a_m, el.e, el.raan_rad, el.argp_rad, el.M0_rad])
    if with_decay and t[-1] > 0.0:
        got = _decay_solution(params.replace(orbit_drag_decay_enabled=True), float(t[-1]))
        if got.reentry is not None and t[-1] > got.reentry.t_s:
            raise ReentryError(got.reentry, float(t[-1]))
        Y = np.asarray(got.sol(t)).reshape(5, t.size)
    elif t[-1] > 0.0:
        Y = y0[:, None] + np.outer(rhs(0.0, y0), t)
    else:
        Y = np.repeat(y0[:, None], t.size, axis=1)
    a, e = Y[0], np.maximum(Y[1], 0.0)
    wd, pd, md = j2_secular_rates(a, e, el.i_rad, el.mu_m3_s2, el.j2, el.earth_radius_m)
    n = np.sqrt(el.mu_m3_s2 / a ** 3)
    return MeanElementsHistory(
        t_s=t, a_m=a, e=e, i_rad=np.full_like(a, el.i_rad), raan_rad=Y[2], argp_rad=Y[3], M_rad=Y[4],
        mean_motion_rad_s=n + md, raan_dot_rad_s=np.asarray(wd), argp_dot_rad_s=np.asarray(pd),
        perigee_altitude_km=(a * (1.0 - e) - el.earth_radius_m) * 1e-3,
        apogee_altitude_km=(a * (1.0 + e) - el.earth_radius_m) * 1e-3,
        period_min=_TWO_PI / n / 60.0)


class MissionReplay(NamedTuple):
    """Launch-to-reentry replay of the mean elements with drag decay."""
    lifetime_days: float
    reentry_utc: datetime
    date_period_92_26_min: datetime | None  # first date the mean period falls to 92.26 min (seed)
    history: MeanElementsHistory           # daily samples
    reentry_altitude_km: float


def mission_replay(params: Any, max_days: float = 2000.0, sample_step_days: float = 1.0) -> MissionReplay:
    """Integrate the mean a, e with drag from the epoch until the mean altitude a - R_e falls to
    ``orbit_reentry_altitude_km`` (Eq. 2 density, Cd A/m = orbit_cd_area_over_mass_m2_kg).

    Below ~200 km the remaining life is under a day, so the choice of the stopping altitude moves the
    lifetime by hours, not days.

    Measured with the config (Cd A/m = 0.014 m^2/kg, Eq. 2, launch 1979-10-30 14:16 UTC): life 200.9 days
    (reentry 1980-05-18), mean period 92.26 min on 1980-02-29 at 320 x 450 km. The actual 225.7-day life needs
    Cd A/m = 0.01246 m^2/kg with this averaging (then 92.26 min falls on 1980-03-15)."""
    el, rhs = _decay_rhs_factory(params, True)
    y0 = np.array([el.a_m, el.e, el.raan_rad, el.argp_rad, el.M0_rad])
    sol = solve_ivp(rhs, (0.0, max_days * _DAY_S), y0, method="DOP853", events=_reentry_event(el, params), rtol=1e-9,
                    atol=1e-6, dense_output=True)
    if sol.t_events[0].size == 0:
        raise RuntimeError(f"no reentry within {max_days} days")
    t_re = float(sol.t_events[0][0])
    ts = np.append(np.arange(0.0, t_re, sample_step_days * _DAY_S), t_re)
    Y = sol.sol(ts)
    a, e = Y[0], np.maximum(Y[1], 0.0)
    wd, pd, md = j2_secular_rates(a, e, el.i_rad, el.mu_m3_s2, el.j2, el.earth_radius_m)
    n = np.sqrt(el.mu_m3_s2 / a ** 3)
    hist = MeanElementsHistory(
        t_s=ts, a_m=a, e=e, i_rad=np.full_like(a, el.i_rad), raan_rad=Y[2], argp_rad=Y[3], M_rad=Y[4],
        mean_motion_rad_s=n + md, raan_dot_rad_s=np.asarray(wd), argp_dot_rad_s=np.asarray(pd),
        perigee_altitude_km=(a * (1.0 - e) - el.earth_radius_m) * 1e-3,
        apogee_altitude_km=(a * (1.0 + e) - el.earth_radius_m) * 1e-3, period_min=_TWO_PI / n / 60.0)
    # period 92.26 min: root of the dense solution's period on a fine grid
    p_target_s = 92.26 * 60.0
    tf = np.linspace(0.0, t_re, 20001)
    pf = _TWO_PI * np.sqrt(sol.sol(tf)[0] ** 3 / el.mu_m3_s2)
    idx = np.nonzero(pf <= p_target_s)[0]
    date_p = None
    if idx.size and idx[0] > 0:
        j = idx[0]
        tp = tf[j - 1] + (p_target_s - pf[j - 1]) * (tf[j] - tf[j - 1]) / (pf[j] - pf[j - 1])
        date_p = el.epoch + timedelta(seconds=float(tp))
    return MissionReplay(lifetime_days=t_re / _DAY_S, reentry_utc=el.epoch + timedelta(seconds=t_re),
                         date_period_92_26_min=date_p, history=hist,
                         reentry_altitude_km=params["orbit_reentry_altitude_km"])


# ------------------------------------------------------------------------------------------- time, Sun
def julian_date(epoch: datetime, t_s: Any = 0.0) -> np.ndarray:
    """Julian date (UTC) of epoch + t_s."""
    ep = epoch.astimezone(timezone.utc) if epoch.tzinfo else epoch.replace(tzinfo=timezone.utc)
    j2000 = datetime(2000, 1, 1, 12, 0, 0, tzinfo=timezone.utc)
    d = (ep - j2000).total_seconds()
    return 2451545.0 + (d + np.asarray(t_s, dtype=np.float64)) / _DAY_S


def gmst_rad(epoch: datetime, t_s: Any = 0.0) -> np.ndarray:
    """Greenwich mean sidereal time, IAU 1982 (Vallado (3-47)), UT1 taken = UTC, in [0, 2 pi).

    GMST[s] = 67310.54841 + (876600 h + 8640184.812866 s) T + 0.093104 T^2 - 6.2e-6 T^3, T in Julian
    centuries of UT1 from J2000.
    """
    ep = epoch.astimezone(timezone.utc) if epoch.tzinfo else epoch.replace(tzinfo=timezone.utc)
    j2000 = datetime(2000, 1, 1, 12, 0, 0, tzinfo=timezone.utc)
    d0 = (ep - j2000).total_seconds()
    d = d0 + np.asarray(t_s, dtype=np.float64)                  # s of UT1 since J2000
    T = d / (_DAY_S * 36525.0)
    # 876600 h * 3600 s/h per century = the mean solar day's 86400 s per day: split it off exactly
    # (876600 h * 3600 s/h) T is exactly d seconds (36525 days of 86400 s), so it reduces to d mod 86400
    sec = 67310.54841 + np.mod(d, _DAY_S) + 8640184.812866 * T + 0.093104 * T * T - 6.2e-6 * T ** 3
    return np.mod(sec * (_TWO_PI / _DAY_S), _TWO_PI)


def sun_unit_N(epoch: datetime, t_s: Any = 0.0) -> np.ndarray:
    """Unit vector to the Sun in N (mean equator and equinox of date), Astronomical Almanac low precision:
    L = 280.460 + 0.9856474 n, g = 357.528 + 0.9856003 n (deg), lambda = L + 1.915 sin g + 0.020 sin 2g,
    eps = 23.439 - 4e-7 n, n = JD - 2451545.0."""
    n = julian_date(epoch, t_s) - 2451545.0
    L = np.radians(280.460 + 0.9856474 * n)
    g = np.radians(357.528 + 0.9856003 * n)
    lam = L + np.radians(1.915) * np.sin(g) + np.radians(0.020) * np.sin(2.0 * g)
    eps = np.radians(23.439 - 4.0e-7 * n)
    return np.stack([np.cos(lam), np.cos(eps) * np.sin(lam), np.sin(eps) * np.sin(lam)], axis=-1)


def in_eclipse_cylindrical(r_N_m: np.ndarray, sun_N_unit: np.ndarray, earth_radius_m: float) -> np.ndarray:
    """Cylindrical shadow: behind the Earth (r . s < 0) and within R_e of the Earth-Sun line."""
    r = np.asarray(r_N_m)
    s = np.asarray(sun_N_unit)
    along = np.sum(r * s, axis=-1)
    perp2 = np.sum(r * r, axis=-1) - along * along
    return (along < 0.0) & (perp2 < earth_radius_m ** 2)
