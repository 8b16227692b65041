"""The closed-form roll-yaw motion (seed Eqs. 29-37) against the engine's nonlinear closed-loop simulator.

Setting (the seed's closed-form assumptions): circular orbit of ``paper_rollyaw_orbit_period_min`` starting at
the ascending node, J2 and drag decay off, coefficient aerodynamics (Eqs. 4-14) with Eq. 2 density and Eq. 1
rotation, gravity gradient, NO magnetic torque and no coil firing (flight software in ``pitch_only``: the
pitch loop holds pitch, roll and yaw are free). One batch member per boom length, trim + offsets
(``paper_trace_boom_offsets_m``, seed Figs. 8-11).
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, NamedTuple

import numpy as np

from . import equations as paper
from . import observables as O
from ..core.params import Params
from . import scenarios as S

__all__ = ["closed_form_setting", "DateSetting", "on_date", "rollyaw_sim_params", "compare_closed_form", "arc_rms_deg", "elliptic_traces"]


def closed_form_setting(p: Params) -> Params:
    """``p`` in the setting of the seed's roll/yaw analysis: the pitch loop only, coils and magnetic torque off, no
    solar pressure, the coefficient aerodynamics on an exponential atmosphere."""
    return p.replace(fsw_mode="pitch_only", coils_enabled=False, magnetic_torque_enabled=False,
                     srp_enabled=False, aero_model="coefficient", atmosphere_density_model="exponential",
                     magnetic_model="dipole")  # no magnetic torque: the cheap field model suffices


class DateSetting(NamedTuple):
    """A model on the replay's mean orbit of a date (``on_date``)."""

    params: Params
    a_m: float
    e: float
    theta_e_rad: float         # Eq. 23's integral equilibrium pitch on that orbit: the bias the seed commands
    orbit_period_s: float


def on_date(mission_params: Params, hist: S.MissionHistory, date: str, closed_form: bool = True) -> DateSetting:
    """``mission_params`` on the replay's mean orbit of ``date`` (``scenarios.params_on_date``), in the closed-form
    setting (``closed_form_setting``) unless ``closed_form`` is off, with that orbit's elements, Eq. 23's
    equilibrium pitch for these parameters and the orbit period."""
    p = S.params_on_date(mission_params, hist, date)
    if closed_form:
        p = closed_form_setting(p)
    a, e, _ = S.elements_on(hist, S.utc(date))
    theta_e = paper.equilibrium_pitch_integral_series_rad(a, e, p, n_terms=(12, 12))            # Eq. 23
    return DateSetting(p, a, e, theta_e, 2.0 * math.pi / float(paper.orbit_rate_rad_s(a, paper._mu_m3_s2(p))))


def rollyaw_sim_params(params: Params) -> Params:
    """The configured spacecraft in the closed-form setting (see module docstring), with the pitch bias
    uplinked at the integral equilibrium angle of Eq. 23 for this orbit (the seed's practice: it nulls the
    secular pitch torque, so the wheel momentum, hence h_w in Eqs. 27-30, stays constant without dumps)."""
    circ = S.circular_params(params, float(params["paper_rollyaw_orbit_period_min"]))
    circ = closed_form_setting(circ)
    a_m = paper.semi_major_axis_for_period_m(float(params["paper_rollyaw_orbit_period_min"]) * 60.0,
                                             paper._mu_m3_s2(params))
    theta_e = paper.equilibrium_pitch_integral_series_rad(a_m, 0.0, circ, n_terms=(12, 12))     # Eq. 23, e = 0
    return circ.replace(pitch_bias_deg=math.degrees(theta_e))


def arc_rms_deg(da: np.ndarray, dd: np.ndarray, incl_rad: float) -> float:
    """RMS great-circle offset for small differences in relative right ascension and declination about NON
    (whose declination is i - 90 deg, so an RA difference spans da sin i of arc), deg."""
    return float(np.degrees(np.sqrt(np.mean((da * math.sin(incl_rad)) ** 2 + dd ** 2))))


def _beat_period_days(t: np.ndarray, al: np.ndarray, de: np.ndarray, c: paper.RollYawCoefficients,
                      incl: float) -> float:
    """Period of the slow motion about (0, delta_f) in a trace: slope of the unwrapped polar angle (least
    squares after the first orbit), days. NaN for a trace shorter than two orbits."""
    keep = t > 2 * math.pi / c.w0
    if keep.sum() < 10:
        return float("nan")
    ang = np.unwrap(np.arctan2(de - c.delta_f, al * math.sin(incl)))
    slope = np.polyfit(t[keep], ang[keep], 1)[0]
    return float(2 * math.pi / slope / 86400.0)


def compare_closed_form(params: Params, quick: bool = False, days: float | None = None) -> dict[str, Any]:
    """Run the engine's ``simulate`` for every boom length and compare the pitch-axis right ascension and
    declination relative to NON with the seed's closed form (Eqs. 33-37) and with the exact solution of
    Eqs. 29-30, both started from the simulation's initial roll and yaw. Returns traces and RMS figures."""
    from ..core import frames
    from ..sim import simulate

    p = rollyaw_sim_params(params)
    trim = paper.trim_boom_length_m(p)
    offsets = list(p["paper_trace_boom_offsets_m"])
    lengths = np.array([min(max(trim + o, 0.0), float(p["trim_boom_length_max_m"])) for o in offsets])
    n_days = days if days is not None else (0.5 if quick else float(p["paper_trace_days"]))
    overrides = {"trim_boom_length_initial_m": lengths, "boom_length_cmd_m": lengths}
    res = simulate(p, n_days, seeds=[int(p["seed"])] * len(lengths), member_overrides=overrides,
                   record_every=int(p["paper_sim_record_every"]))
    t = np.asarray(res.t_s, dtype=float)
    mu = paper._mu_m3_s2(p)
    a_m = paper.semi_major_axis_for_period_m(float(p["paper_rollyaw_orbit_period_min"]) * 60.0, mu)
    incl = math.radians(float(p["orbit_inclination_deg"]))
    out: dict[str, Any] = {"days": n_days, "pitch_bias_deg": float(p["pitch_bias_deg"]), "trim_length_m": trim, "lengths_m": lengths.tolist(),
                           "offsets_m": offsets, "t_s": t, "traces": {}, "rms_deg": {}, "rms_exact_deg": {},
                           "altitude_km": a_m / 1e3 - float(p["earth_radius_km"])}
    # the run's own V_d^2 / V_sc^2 (relative wind incl. super-rotation, from the simulated environment)
    env = res.env
    lam = 1.0 + float(p["atmosphere_superrotation_scale"]) * (np.asarray(env["lambda_kh"]) - 1.0)
    v_rel = np.asarray(env["v_N_m_s"]) - lam[:, None] * np.asarray(env["omega_cross_r_N_m_s"])
    wind_factor = float(np.mean(np.sum(v_rel ** 2, axis=1)) / np.mean(np.sum(np.asarray(env["v_N_m_s"]) ** 2, axis=1)))
    out["wind_factor_Vd2_over_Vsc2"] = wind_factor
    out["beat_period_sim_inputs_days"] = {}
    out["mean_h_wheel_Nms"] = {}
    for k, L in enumerate(lengths):
        c = S.rollyaw_conditions(p, a_m, 0.0, float(L))
        psi0, phi0 = float(res.euler_BO_rad[k, 0, 0]), float(res.euler_BO_rad[k, 0, 1])
        t_rel = t - t[0]
        al_cf, de_cf = paper.rollyaw_closed_form_seed(t_rel, c, phi0, psi0)
        ph_x, ps_x = paper.rollyaw_linear_exact(t_rel, c, phi0, psi0)
        al_x, de_x = frames.ra_dec_from_rollyaw_small(ph_x, ps_x, c.w0 * t, incl)
        al_s = np.asarray(res.ra_rel_non_rad[k], dtype=float)
        de_s = np.asarray(res.dec_rel_non_rad[k], dtype=float)
        key = f"{L:.2f} m (trim{offsets[k]:+.2f})"
        out["traces"][key] = {"alpha_sim": al_s, "delta_sim": de_s, "alpha_cf": al_cf, "delta_cf": de_cf,
                              "alpha_exact": np.asarray(al_x), "delta_exact": np.asarray(de_x),
                              "long_period_days": c.long_period_s / 86400.0, "delta_f_deg": math.degrees(c.delta_f)}
        out["rms_deg"][key] = arc_rms_deg(al_cf - al_s, de_cf - de_s, incl)
        out["rms_exact_deg"][key] = arc_rms_deg(np.asarray(al_x) - al_s, np.asarray(de_x) - de_s, incl)
        first = t_rel <= 2 * math.pi / c.w0
        out.setdefault("rms_first_orbit_deg", {})[key] = arc_rms_deg((al_cf - al_s)[first], (de_cf - de_s)[first], incl)
        out.setdefault("beat_period_days", {})[key] = {"closed_form": c.long_period_s / 86400.0,
                                                       "simulation": _beat_period_days(t_rel, al_s, de_s, c, incl)}
        # Eq. 37 again with the run's inputs: V_d^2 instead of V_sc^2 and the run's mean wheel momentum
        h_mean = float(np.mean(res.h_wheel_Nms[k]))
        H0 = paper.wheel_momentum_Nms(p) + float(p["inertia_Iyy_kg_m2"]) * c.w0
        H1 = h_mean + float(p["inertia_Iyy_kg_m2"]) * c.w0
        c_run = dataclasses.replace(c, eps2=c.eps2 * wind_factor * H0 / H1, eps1=c.eps1 * H0 / H1)
        out["beat_period_sim_inputs_days"][key] = c_run.long_period_s / 86400.0
        out["mean_h_wheel_Nms"][key] = h_mean
    out["rms_deg_max"] = max(out["rms_deg"].values())
    return out


def elliptic_traces(mission_params: Params, hist: S.MissionHistory, date: str, offsets_m: tuple[float, ...],
                    days: float) -> dict[str, Any]:
    """Like the seed's Fig. 11: the engine's simulation on the replay's (elliptic, J2-drifting) mean orbit of
    ``date``, starting at the ascending node, pitch bias at Eq. 23's angle for that orbit, coils off, for
    trim + each offset; the circular closed form with the orbit-averaged P_d overlaid. Off trim the density
    variation over the eccentric orbit turns the yaw bias torque into an orbital-frequency forcing near the
    roll-yaw resonance (omega_3 ~ w0) and a net drift, which the circular closed form cannot show."""
    from ..sim import simulate

    p, a, e, theta_e, _ = on_date(mission_params, hist, date)
    p = p.replace(pitch_bias_deg=math.degrees(theta_e))
    trim = O.model_trim_length_m(p)
    lengths = np.array([min(max(trim + o, 0.0), float(p["trim_boom_length_max_m"])) for o in offsets_m])
    res = simulate(p, days, seeds=[int(p["seed"])] * len(lengths),
                   member_overrides={"trim_boom_length_initial_m": lengths, "boom_length_cmd_m": lengths},
                   record_every=int(p["paper_sim_record_every"]))
    t = np.asarray(res.t_s, dtype=float)
    out: dict[str, Any] = {"date": date, "days": days, "t_s": t, "traces": {}, "pitch_bias_deg": math.degrees(theta_e),
                           "perigee_km": float(p["orbit_perigee_altitude_km"]),
                           "apogee_km": float(p["orbit_apogee_altitude_km"])}
    for k, L in enumerate(lengths):
        c = S.rollyaw_conditions(p, a, e, float(L))
        psi0, phi0 = float(res.euler_BO_rad[k, 0, 0]), float(res.euler_BO_rad[k, 0, 1])
        al_cf, de_cf = paper.rollyaw_closed_form_seed(t - t[0], c, phi0, psi0)
        al_s = np.asarray(res.ra_rel_non_rad[k], dtype=float)
        de_s = np.asarray(res.dec_rel_non_rad[k], dtype=float)
        # distance of +y_B from NON, exact: y_B in O is row 2 of dcm_BO = [-cos phi sin psi, cos phi cos psi, sin phi]
        dist = np.degrees(np.arccos(np.clip(np.cos(res.euler_BO_rad[k, :, 1]) * np.cos(res.euler_BO_rad[k, :, 0]),
                                            -1.0, 1.0)))
        out["traces"][f"{L:.2f} m (trim{offsets_m[k]:+.2f})"] = {
            "alpha_sim": al_s, "delta_sim": de_s, "alpha_cf": al_cf, "delta_cf": de_cf,
            "delta_f_deg": math.degrees(c.delta_f), "long_period_days": c.long_period_s / 86400.0,
            "distance_from_non_deg": dist, "max_distance_deg": float(dist.max()),
            "day_beyond_30_deg": float(t[np.argmax(dist > 30.0)] / 86400.0) if (dist > 30.0).any() else None}
    return out
