"""Orbit conditions for the seed's analyses: the mission life replayed as mean elements (env's
``orbit.mission_replay``), the elements on a given date, orbit-averaged dynamic pressure, the wind angle psi*
at the ascending node (env's exact ``wind_angles_O``), and the circular-orbit roll-yaw set-up that the
closed form (Eqs. 29-37) and the engine's nonlinear simulator share.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import datetime, timezone
from functools import lru_cache
from typing import Any, Mapping

import numpy as np

from . import equations as paper
from ..core.params import Params

__all__ = ["SEED_DATES_FIG4", "SEED_DATES_FIG5", "MissionHistory", "mission_history", "elements_on",
           "orbit_averaged_dynamic_pressure_Pa", "psi_star_at_ascending_node_rad", "circular_params",
           "rollyaw_conditions", "utc", "calibrated_decay_params", "params_on_date"]

# the dates of the seed's Figs. 4 and 5 (orbits for the instantaneous pitch equilibrium), seed text
SEED_DATES_FIG4 = ("1979-12-16", "1980-01-22", "1980-03-13")
SEED_DATES_FIG5 = ("1980-05-04", "1980-05-14", "1980-05-17")


def utc(date: str) -> datetime:
    """'YYYY-MM-DD' (or ISO time) -> aware UTC datetime."""
    d = datetime.fromisoformat(date)
    return d.replace(tzinfo=timezone.utc) if d.tzinfo is None else d


@dataclass(frozen=True)
class MissionHistory:
    """Mean elements from launch to reentry on a regular grid (env's drag-decay replay)."""

    epoch: datetime
    t_s: np.ndarray
    a_m: np.ndarray
    e: np.ndarray
    argp_rad: np.ndarray
    raan_rad: np.ndarray
    i_rad: np.ndarray
    period_min: np.ndarray
    perigee_km: np.ndarray
    apogee_km: np.ndarray
    reentry_utc: datetime
    lifetime_days: float
    date_period_92_26_min: datetime | None

    def dates(self) -> list[datetime]:
        from datetime import timedelta

        return [self.epoch + timedelta(seconds=float(t)) for t in self.t_s]


@lru_cache(maxsize=4)
def _mission_history_cached(key: tuple[tuple[str, Any], ...], step_days: float) -> MissionHistory:
    from ..core import orbit

    params = Params(dict(key))
    rep = orbit.mission_replay(params, sample_step_days=step_days)
    h = rep.history
    return MissionHistory(params.epoch, np.asarray(h.t_s), np.asarray(h.a_m), np.asarray(h.e),
                          np.asarray(h.argp_rad), np.asarray(h.raan_rad), np.asarray(h.i_rad),
                          np.asarray(h.period_min),
                          np.asarray(h.perigee_altitude_km), np.asarray(h.apogee_altitude_km),
                          rep.reentry_utc, float(rep.lifetime_days), rep.date_period_92_26_min)


def mission_history(params: Params, step_days: float = 0.25) -> MissionHistory:
    """Launch (epoch_utc) to reentry, mean a, e, argp every ``step_days`` (cached per parameter set)."""
    key = tuple(sorted((k, v) for k, v in params.items()))
    return _mission_history_cached(key, step_days)


def calibrated_decay_params(params: Params) -> tuple[Params, float]:
    """``params`` with ``orbit_cd_area_over_mass_m2_kg`` chosen so that the env's mission replay re-enters at
    ``paper_reentry_utc`` (brentq on the lifetime; the ref's 0.014 m^2/kg is a cruder fit). Returns the
    parameters and the lifetime miss in hours (|replay - reentry|). The decay depends on the density only through
    atmosphere_density_scale x Cd A/m (``core.orbit.drag_decay_rates``): the calibration is made at scale 1 and
    its Cd A/m divided by the configured scale, so any scale keeps the bracket."""
    from scipy.optimize import brentq

    from ..core import orbit
    from ..core.params import parse_utc

    target_days = (parse_utc(params["paper_reentry_utc"]) - params.epoch).total_seconds() / 86400.0
    s = float(params["atmosphere_density_scale"])
    unit = params.replace(atmosphere_density_scale=1.0)

    def miss(b: float) -> float:
        return float(orbit.mission_replay(unit.replace(orbit_cd_area_over_mass_m2_kg=b),
                                          sample_step_days=10.0).lifetime_days) - target_days

    b = round(brentq(miss, 0.002, 0.05, xtol=1e-7), 7)
    out = params.replace(orbit_cd_area_over_mass_m2_kg=b / s)
    return out, abs(miss(b)) * 24.0


def elements_on(hist: MissionHistory, when: datetime) -> tuple[float, float, float]:
    """(a_m, e, argp_rad) on a date, linearly interpolated in the history (argp unwrapped)."""
    t = (when - hist.epoch).total_seconds()
    if not hist.t_s[0] <= t <= hist.t_s[-1]:
        raise ValueError(f"{when:%Y-%m-%d} is outside the mission replay ({hist.epoch:%Y-%m-%d} to "
                         f"{hist.reentry_utc:%Y-%m-%d})")
    argp = np.unwrap(hist.argp_rad)
    return (float(np.interp(t, hist.t_s, hist.a_m)), float(np.interp(t, hist.t_s, hist.e)),
            float(np.interp(t, hist.t_s, argp)) % (2 * math.pi))


def params_on_date(params: Params, hist: MissionHistory, date: str) -> Params:
    """The configured spacecraft on the replay's mean orbit of ``date``, epoch at 00:00 UTC moved to the next
    ascending node (mean anomaly chosen so that the argument of latitude is 0), drag decay off (days-long runs).
    """
    when = utc(date)
    t = (when - hist.epoch).total_seconds()
    a, e, argp = elements_on(hist, when)
    raan = float(np.interp(t, hist.t_s, np.unwrap(hist.raan_rad))) % (2 * math.pi)
    f0 = (-argp) % (2 * math.pi)                                     # argument of latitude argp + f = 0
    E0 = 2.0 * math.atan2(math.sqrt(1 - e) * math.sin(f0 / 2), math.sqrt(1 + e) * math.cos(f0 / 2))
    M0 = (E0 - e * math.sin(E0)) % (2 * math.pi)                     # Kepler's equation
    re_km = float(params["earth_radius_km"])
    return params.replace(epoch_utc=when.strftime("%Y-%m-%dT%H:%M:%S"),
                          orbit_perigee_altitude_km=a * (1 - e) / 1e3 - re_km,
                          orbit_apogee_altitude_km=a * (1 + e) / 1e3 - re_km,
                          orbit_arg_perigee_deg=math.degrees(argp), orbit_raan_deg=math.degrees(raan),
                          orbit_mean_anomaly_deg=math.degrees(M0), orbit_drag_decay_enabled=False)


def orbit_averaged_dynamic_pressure_Pa(a_m: float, e: float, params: Mapping[str, Any]) -> float:
    """Orbit average (over the true anomaly, the seed's dt = df/w0 approximation) of P_d = rho V_sc^2 / 2 with
    rho = rho0 exp(K0 cos f) (Eqs. 21-22): rho0 mu Q / (2 a (1 - e^2)), Q = (1 + e^2) K1 + 2 e K2 (Eq. 23's
    factor, K1 = I0(K0), K2 = I1(K0) summed to convergence), Pa."""
    rho0, K0 = paper._rho0_K0(a_m, e, params)
    K1, K2 = paper.bessel_series_K1_K2(K0, 12, 12)
    Q = (1 + e * e) * K1 + 2 * e * K2
    return rho0 * paper._mu_m3_s2(params) * Q / (2.0 * a_m * (1.0 - e * e))


def psi_star_at_ascending_node_rad(h_km: float, params: Mapping[str, Any]) -> float:
    """psi* (exact, env's ``wind_angles_O``) at the ascending node of a circular orbit at altitude h, with the
    configured atmosphere rotation (Eq. 1 King-Hele by default), rad. Eq. 14's amplitude to first order."""
    from ..core import aerodynamics, atmosphere, frames

    mu = paper._mu_m3_s2(params)
    r = (float(params["earth_radius_km"]) + h_km) * 1e3
    i = math.radians(float(params["orbit_inclination_deg"]))
    v = math.sqrt(mu / r)
    r_N = np.array([r, 0.0, 0.0])                                   # ascending node on x_N (RAAN 0)
    v_N = np.array([0.0, v * math.cos(i), v * math.sin(i)])
    lam = atmosphere.rotation_lambda(np.array([h_km]), params)
    v_rel_N = atmosphere.relative_wind_N(v_N[None, :], r_N[None, :], lam, float(params["earth_rate_rad_s"]))[0]
    v_rel_O = np.asarray(frames.dcm_ON(r_N, v_N)) @ v_rel_N
    return float(aerodynamics.wind_angles_O(np.ascontiguousarray(v_rel_O))[2])


def circular_params(params: Params, period_min: float) -> Params:
    """The configured spacecraft in a circular orbit of the given period, starting at the ascending node
    (argp = 0, M = 0, so the argument of latitude is w0 t), J2 and drag decay off: the setting of the seed's
    closed-form analysis (Eqs. 29-37)."""
    mu = paper._mu_m3_s2(params)
    a_m = paper.semi_major_axis_for_period_m(period_min * 60.0, mu)
    h_km = a_m / 1e3 - float(params["earth_radius_km"])
    return params.replace(orbit_perigee_altitude_km=h_km, orbit_apogee_altitude_km=h_km, orbit_arg_perigee_deg=0.0,
                          orbit_mean_anomaly_deg=0.0, orbit_j2_enabled=False, orbit_drag_decay_enabled=False)


def rollyaw_conditions(params: Mapping[str, Any], a_m: float, e: float, L_m: float,
                       psi_at_perigee: bool = False) -> paper.RollYawCoefficients:
    """Eqs. 29-30 coefficients for an orbit (a, e): w0 the mean motion, P_d orbit-averaged, psi* amplitude at
    the mean altitude a - R_e (or at the perigee altitude a (1 - e) - R_e, where the drag acts), inclination from
    config."""
    mu = paper._mu_m3_s2(params)
    w0 = float(paper.orbit_rate_rad_s(a_m, mu))
    P_d = orbit_averaged_dynamic_pressure_Pa(a_m, e, params)
    h_km = a_m * ((1.0 - e) if psi_at_perigee else 1.0) / 1e3 - float(params["earth_radius_km"])
    psi_amp = psi_star_at_ascending_node_rad(h_km, params)
    return paper.rollyaw_coefficients(params, L_m, P_d, w0, psi_amp, math.radians(float(params["orbit_inclination_deg"])))
