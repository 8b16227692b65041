"""The table of `magsat paper`: one row per number the seed states (test/reference/seed_numbers.yaml), with
the project's value, how it was computed and the verdict (agrees within the named tolerance / differs, why).

Each row's project value comes from a function ``_row_<key>(ctx) -> (value, method, note)``; ``verdict``
applies the tolerance of the data file. Nothing here is a hard-coded answer: every project value is computed
from the models (paper/equations.py, the env's orbit/atmosphere/aerodynamics, the engine's dynamics and simulator).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from datetime import datetime, timedelta
from functools import cached_property
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

from . import equations as paper
from . import observables as O
from ..core.errors import MagsatError
from ..core.params import Params
from . import scenarios as S

__all__ = ["seed_numbers_path", "load_seed_numbers", "Row", "Context", "build_table", "verdict", "format_table"]


def seed_numbers_path() -> Path:
    """test/reference/seed_numbers.yaml of the source tree."""
    return Path(__file__).resolve().parents[2] / "test" / "reference" / "seed_numbers.yaml"


def load_seed_numbers(path: Path | None = None) -> list[dict[str, Any]]:
    """The seed's numbers with provenance and tolerances; checks every row has what the table needs."""
    p = path or seed_numbers_path()
    try:
        with open(p, encoding="utf-8") as f:
            doc = yaml.safe_load(f)
    except FileNotFoundError:
        raise MagsatError(f"{p}: seed-number table not found (it ships in the source tree under test/reference)") from None
    rows = doc.get("rows") if isinstance(doc, dict) else None
    if not isinstance(rows, list) or not rows:
        raise MagsatError(f"{p}: expected a mapping with a non-empty 'rows' list")
    for r in rows:
        missing = {"key", "statement", "seed", "unit", "where", "tolerance"} - set(r)
        if missing:
            raise MagsatError(f"{p}: row {r.get('key', '?')!r} lacks {sorted(missing)}")
        tol = r["tolerance"]
        if tol.get("kind") not in {"abs", "rel", "factor", "range", "sign", "exact"} or "why" not in tol:
            raise MagsatError(f"{p}: row {r['key']!r}: tolerance needs kind in abs/rel/factor/range/sign/exact and why")
    return rows


@dataclass
class Row:
    key: str
    statement: str
    seed: Any
    unit: str
    project: Any
    method: str
    verdict: str          # "agrees" | "differs" | "input" | "not computed"
    tolerance: str
    note: str = ""

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def verdict(seed: Any, project: Any, tol: dict[str, Any]) -> bool:
    """True if ``project`` agrees with ``seed`` within ``tol`` (see the data file's header)."""
    kind, v = tol["kind"], float(tol.get("value", 0.0))
    if kind == "abs":
        return abs(float(project) - float(seed)) <= v
    if kind == "rel":
        return abs(float(project) - float(seed)) <= v * abs(float(seed))
    if kind == "factor":
        r = float(project) / float(seed)
        return 1.0 / v <= r <= v
    if kind == "range":
        lo, hi = seed
        if isinstance(lo, str) or isinstance(lo, datetime) or hasattr(lo, "year"):
            lo_d, hi_d = S.utc(str(lo)), S.utc(str(hi))
            pj = project if isinstance(project, datetime) else S.utc(str(project))
            return lo_d - timedelta(days=v) <= pj <= hi_d + timedelta(days=v)
        return float(lo) - v <= float(project) <= float(hi) + v
    if kind == "sign":
        return str(project) == str(seed)
    return True


@dataclass
class Context:
    """Shared, lazily computed inputs of the rows. ``quick`` shortens the nonlinear simulation."""

    params: Params
    quick: bool = False
    progress: Callable[[str], None] = field(default=lambda msg: None)

    @cached_property
    def decay(self) -> tuple[Params, float]:
        self.progress("calibrating the orbit decay to the reentry date")
        return S.calibrated_decay_params(self.params)

    @property
    def mission_params(self) -> Params:
        return self.decay[0]

    @cached_property
    def history(self) -> S.MissionHistory:
        self.progress("replaying the mean elements from launch to reentry")
        return S.mission_history(self.mission_params)

    @property
    def trim_L(self) -> float:
        """The model's trim: zero yaw bias (Eqs. 8-9 for the printed law, plus any boom-law and CoM terms)."""
        return O.model_trim_length_m(self.params)

    @cached_property
    def circular(self) -> Params:
        """The configured spacecraft on the circular orbit of ``paper_rollyaw_orbit_period_min``."""
        return S.circular_params(self.params, float(self.params["paper_rollyaw_orbit_period_min"]))

    @property
    def w0_rollyaw(self) -> float:
        return 2 * math.pi / (float(self.params["paper_rollyaw_orbit_period_min"]) * 60.0)

    @cached_property
    def params_ref_wheel(self) -> Params:
        """The configured spacecraft with the ref's 3.0 N m s wheel (J_w rescaled at the nominal speed)."""
        h = float(self.params["paper_wheel_momentum_ref_Nms"])
        jw = h / (float(self.params["wheel_speed_nominal_rpm"]) * 2 * math.pi / 60.0)
        return self.params.replace(wheel_inertia_kg_m2=jw)

    @cached_property
    def eq26(self) -> tuple[paper.Eq26Result, paper.Eq26Result]:
        Ixx, Iyy, Izz = (float(self.params[f"inertia_I{a}_kg_m2"]) for a in ("xx", "yy", "zz"))
        hw = -float(self.params["paper_wheel_momentum_ref_Nms"])
        return (paper.rollyaw_characteristic_eq26(Ixx, Iyy, Izz, hw, self.w0_rollyaw, gravity_gradient=False),
                paper.rollyaw_characteristic_eq26(Ixx, Iyy, Izz, hw, self.w0_rollyaw, gravity_gradient=True))

    @cached_property
    def linearization(self) -> paper.NumericalLinearization:
        self.progress("linearizing the nonlinear dynamics (finite-difference Jacobian)")
        return paper.linearize_full_dynamics(self.params_ref_wheel, 2 * math.pi / self.w0_rollyaw,
                                             float(self.params["paper_jacobian_step"]))

    def elements(self, date: str) -> tuple[float, float, float]:
        return S.elements_on(self.history, S.utc(date))

    @cached_property
    def panel(self) -> dict[str, Any]:
        from ..core import aerodynamics

        self.progress("fitting the coefficient model to the panel model (env)")
        return aerodynamics.panel_fit_report(self.params)

    @cached_property
    def singularity(self) -> tuple[datetime, float, float] | None:
        """(date, a_m, e) where Eq. 23's denominator crosses zero on the mission replay, or None."""
        return self._singularity(self.history, self.mission_params)

    @cached_property
    def singularity_uncalibrated(self) -> tuple[datetime, float, float] | None:
        """The same on the replay with the configured (uncalibrated) Cd A/m."""
        return self._singularity(S.mission_history(self.params), self.params)

    @staticmethod
    def _singularity(h: S.MissionHistory, params: Params) -> tuple[datetime, float, float] | None:
        return O.singularity(h, params)

    @cached_property
    def elliptic(self) -> dict[str, Any]:
        """The seed's Fig. 11 setting: the 1980-01-22 mean orbit, boom at trim and trim + 1.3 m."""
        from . import rollyaw_sim

        self.progress("simulating the 1980-01-22 elliptic orbit at trim, + 0.09 m and + 1.3 m (cf. Figs. 9, 11)")
        return rollyaw_sim.elliptic_traces(self.mission_params, self.history, "1980-01-22", (0.0, 0.09, 1.3),
                                           0.5 if self.quick else float(self.params["paper_trace_days"]))

    @cached_property
    def rollyaw_sim(self) -> dict[str, Any]:
        from . import rollyaw_sim

        self.progress("simulating the roll-yaw motion (engine's nonlinear simulator)")
        return rollyaw_sim.compare_closed_form(self.params, quick=self.quick)


def _date(d: datetime) -> str:
    return f"{d:%Y-%m-%d}"


# ------------------------------------------------------------------------------------------------ the rows
def _row_rollyaw_orbit_period_min(ctx: Context) -> tuple[Any, str, str]:
    d = ctx.history.date_period_92_26_min
    return (float(ctx.params["paper_rollyaw_orbit_period_min"]),
            "input (paper_rollyaw_orbit_period_min)",
            f"the mission replay's mean period reaches 92.26 min on {_date(d) if d else 'never'} "
            f"(Cd A/m calibrated to {ctx.mission_params['orbit_cd_area_over_mass_m2_kg']:.5f} m^2/kg so that "
            f"reentry falls on {_date(ctx.history.reentry_utc)}); circular orbit at "
            f"{ctx.circular['orbit_perigee_altitude_km']:.1f} km")


def _row_eq26_nutation_period_s(ctx: Context) -> tuple[Any, str, str]:
    free, gg = ctx.eq26
    Ixx, Iyy, Izz = (float(ctx.params[f"inertia_I{a}_kg_m2"]) for a in ("xx", "yy", "zz"))
    h_cfg = paper.wheel_momentum_Nms(ctx.params)
    cfg = paper.rollyaw_characteristic_eq26(Ixx, Iyy, Izz, -h_cfg, ctx.w0_rollyaw, True)
    return (gg.nutation_period_s, "Eq. 26 roots (constant term read as a product) plus the gravity-gradient roll "
            f"stiffness, h_w = {float(ctx.params['paper_wheel_momentum_ref_Nms']):g} N m s, Ixx/Iyy/Izz = "
            f"{Ixx:g}/{Iyy:g}/{Izz:g} kg m^2, {float(ctx.params['paper_rollyaw_orbit_period_min']):g}-min orbit",
            f"torque-free Eq. 26 as printed gives {free.nutation_period_s:.2f} s; the configured wheel "
            f"({float(ctx.params['wheel_inertia_kg_m2']):g} kg m^2 x {float(ctx.params['wheel_speed_nominal_rpm']):g} rpm "
            f"= {h_cfg:.3f} N m s) gives {cfg.nutation_period_s:.2f} s")


def _row_eq26_long_period_min(ctx: Context) -> tuple[Any, str, str]:
    free, gg = ctx.eq26
    return (gg.long_period_min, "Eq. 26 roots plus the gravity-gradient roll stiffness",
            f"the torque-free Eq. 26 as printed has its long root at exactly the orbital period "
            f"({free.long_period_min:.2f} min): the seed's 92.10 min needs the gravity-gradient term, which the "
            "printed equation lacks")


def _row_linearized_nutation_period_s(ctx: Context) -> tuple[Any, str, str]:
    lin = ctx.linearization
    return (lin.nutation_period_s, "central-difference Jacobian of the engine's rigid_body_rhs + env's gg_torque_B "
            "about the orbit-frame equilibrium, circular orbit of paper_rollyaw_orbit_period_min, eigenvalues",
            f"eigenvalues {', '.join(f'{z.real:+.3e}{z.imag:+.3e}j' for z in lin.eigenvalues_1_s)} 1/s")


def _row_linearized_long_period_min(ctx: Context) -> tuple[Any, str, str]:
    return ctx.linearization.long_period_min, "same Jacobian, slow imaginary pair", ""


def _row_pitch_growth_rate_1_s(ctx: Context) -> tuple[Any, str, str]:
    Ixx, Iyy, Izz = (float(ctx.params[f"inertia_I{a}_kg_m2"]) for a in ("xx", "yy", "zz"))
    closed = paper.pitch_gg_growth_rate_1_s(Ixx, Iyy, Izz, ctx.w0_rollyaw)
    return (ctx.linearization.pitch_growth_rate_1_s, "positive real eigenvalue of the same Jacobian",
            f"closed form w0 sqrt(3 (Izz - Ixx) / Iyy) = {closed:.4e} 1/s")


def _row_psi_star_ratio_percent(ctx: Context) -> tuple[Any, str, str]:
    r = paper.psi_star_ratio(350.0, 300.0, ctx.params)
    lo = paper.psi_star_ratio(350.0, 300.0, ctx.params.replace(earth_radius_km=6371.0))
    wa = paper._king_hele_rev_day(np.array([350.0, 300.0]), ctx.params)
    return ((r - 1) * 100.0, "Eq. 14 amplitude (w_a/w0) sin i, e = 0, w_a from Eq. 1, w0 = sqrt(mu/(R_e+h)^3)",
            f"w_a = {wa[0]:.4f} / {wa[1]:.4f} rev/day (ratio alone {100 * (wa[0] / wa[1] - 1):.2f}%), w0 ratio "
            f"adds the rest; with R_e = 6371 km: {(lo - 1) * 100:.3f}%")


def _row_superrotation_peak_km(ctx: Context) -> tuple[Any, str, str]:
    s = paper.superrotation_profile(ctx.params)
    return s["peak_altitude_km"], "argmax of Eq. 1 on a 0.01 km grid", \
        f"peak {s['peak_rev_day']:.4f} rev/day, Lambda = {s['peak_lambda']:.3f}"


def _row_superrotation_top_km(ctx: Context) -> tuple[Any, str, str]:
    s = paper.superrotation_profile(ctx.params)
    return (s["superrotation_top_km"], "highest altitude with Lambda = w_a / w_E > 1 (Eq. 1, env's king_hele_lambda)",
            f"413 km is Eq. 1's breakpoint; there Eq. 1 gives {s['rev_day_at_413_km']:.4f} rev/day (< 1: "
            "already sub-rotating)")


def _row_long_motion_period_days(ctx: Context) -> tuple[Any, str, str]:
    a, e, _ = ctx.elements("1980-01-22")
    period_d = O.long_motion_period_days(ctx.params, a, e, ctx.trim_L)
    sense = O.long_motion_sense(ctx.params, a, e, ctx.trim_L)
    dec = O.long_motion_period_days(ctx.params, *ctx.elements("1979-12-16")[:2], ctx.trim_L)
    mar = O.long_motion_period_days(ctx.params, *ctx.elements("1980-03-13")[:2], ctx.trim_L)
    return (period_d,
            "2 pi / (omega_3 - w0), Eq. 37, orbit-averaged P_d (Eq. 2 density) on the 1980-01-22 mean orbit, trim boom",
            f"{sense} (omega_3 > w0); Dec 16: {dec:.2f} d, Mar 13: {mar:.2f} d; a 5-day period needs P_d |N_J33| "
            f"{period_d / 5.0:.2f} x as large (density or aero yaw stiffness lower than Eqs. 2, 10)")


def _row_trim_point_deg(ctx: Context) -> tuple[Any, str, str]:
    a, e, _ = ctx.elements("1980-01-22")
    c = S.rollyaw_conditions(ctx.params, a, e, ctx.trim_L)
    circ = ctx.circular
    h = circ["orbit_perigee_altitude_km"]
    a2 = (h + float(ctx.params["earth_radius_km"])) * 1e3
    c2 = S.rollyaw_conditions(ctx.params, a2, 0.0, ctx.trim_L)
    return (O.trim_point_deg(ctx.params, a, e, ctx.trim_L), "delta_f, Eq. 36, 1980-01-22 mean orbit, orbit-averaged P_d, psi* from the "
            "env's exact wind angle at the node (Eq. 14)",
            f"super-rotation angle psi_c = {math.degrees(abs(c.psi_c)):.2f} deg; circular orbit of paper_rollyaw_orbit_period_min: "
            f"{math.degrees(c2.delta_f):.2f} deg; positive = pitch axis above NON")


def _row_trim_boom_eq8_9_m(ctx: Context) -> tuple[Any, str, str]:
    return paper.trim_boom_length_m(ctx.params), "sqrt(-N03 / N_L3), Eqs. 8-9", _panel_trim_note(ctx)


def _panel_trim_note(ctx: Context) -> str:
    rep = ctx.panel
    pf = rep["panel_fit"]
    return (f"panel model (env, Eq. 3, no shadowing): zero yaw bias at {pf['zero_yaw_boom_length_m']:.2f} m"
            if pf.get("zero_yaw_boom_length_m") is not None else "panel model: no zero of the yaw bias")


def _row_trim_boom_flight_m(ctx: Context) -> tuple[Any, str, str]:
    L = ctx.trim_L
    n03 = -float(ctx.params["aero_NL_m"][2]) * 4.7 ** 2
    return (L, "the model's trim length (Eqs. 8-9)",
            f"the seed's flight value contradicts its own Eqs. 8-9: trim at 4.7 m needs N03 = {n03:.3f} m^3 "
            f"(printed 0.7593) or N_L3 = {-float(ctx.params['aero_N0_m3'][2]) / 4.7 ** 2:.4f} m (printed -0.0156), "
            f"or an effective boom {L - 4.7:.2f} m longer than deployed")


def _row_trim_boom_parabolic_m(ctx: Context) -> tuple[Any, str, str]:
    return (ctx.trim_L, "the model's trim length (Eqs. 8-9)",
            "the seed's 'theory, parabolic law' value is not reproduced by its printed Eqs. 8-9 either; the three "
            "seed values (4.7, 5.7, 6.98 m) disagree with each other")


def _row_trim_minimizes_drift(ctx: Context) -> tuple[Any, str, str]:
    ell = ctx.elliptic
    items = list(ell["traces"].items())
    k_trim, tr_trim = items[0]
    k_off, tr_off = items[-1]
    d_trim, d_off = tr_trim["max_distance_deg"], tr_off["max_distance_deg"]
    verdict_text = "minimal at trim" if d_trim <= 0.5 * d_off else "not minimal at trim"
    gone = tr_off["day_beyond_30_deg"]
    ratio = math.exp((ell["apogee_km"] - ell["perigee_km"]) / float(ctx.params["atmosphere_scale_height_km"]))
    return (verdict_text, f"largest distance of the pitch axis from NON over {ell['days']:g} d in the engine's "
            "simulation on the 1980-01-22 mean orbit (elliptic, J2), coils off, pitch bias at Eq. 23's angle",
            "; ".join(f"L = {k}: {tr['max_distance_deg']:.1f} deg" for k, tr in items)
            + (f". 1.3 m beyond trim the pitch axis passes 30 deg from NON on day {gone:.1f} and the attitude is "
               f"lost (the seed's Fig. 11 stays bounded over 5 days): the yaw bias, modulated by the {ratio:.0f}:1 "
               "perigee/apogee density ratio of the eccentric orbit (Eq. 2), forces the roll-yaw motion at the orbital rate, next to its "
               "resonance omega_3 ~ w0" if gone is not None else "")
            + "; the trim here is the model's 6.98 m, not the seed's 4.7 m")


def _row_short_motion_sense(ctx: Context) -> tuple[Any, str, str]:
    a2 = (ctx.circular["orbit_perigee_altitude_km"] + float(ctx.params["earth_radius_km"])) * 1e3
    c = S.rollyaw_conditions(ctx.params.replace(inertia_Iyz_kg_m2=1.0), a2, 0.0, ctx.trim_L + 1.3)
    t = np.linspace(0.0, 2 * math.pi / c.w0, 721)
    # steady-state orbital-frequency part of Eqs. 33-34 (the transient and delta_f removed)
    al = ((c.G / c.omega3) * np.cos(c.w0 * t) + (c.A / c.omega3) * np.sin(c.w0 * t)) / math.sin(c.incl_rad)
    de = -(c.G / c.omega3) * np.sin(c.w0 * t) + (c.A / c.omega3) * np.cos(c.w0 * t)
    area = 0.5 * float(np.sum(al[:-1] * de[1:] - al[1:] * de[:-1]))
    sense = "clockwise" if area < 0 else "counterclockwise"
    return (sense, "sign of the area swept by the orbital-frequency terms of Eqs. 33-34 (RA to the right, Dec up, "
            "seen from outside the sphere along +y)",
            "true for any G and A; in the project's nominal model Iyz = 0 so G = 0 and only the aerodynamic bias "
            "(boom off trim) drives it — the seed's attribution to products of inertia needs Iyz != 0")


def _row_singularity_date(ctx: Context) -> tuple[Any, str, str]:
    if ctx.singularity is None:
        return "none", "zero of Eq. 23's denominator on the mission replay", "no crossing before reentry"
    when, a, e = ctx.singularity
    return (when, "zero of Eq. 23's denominator 6 (Ixx - Izz)/(a(1-e^2))^2 - Q rho0 N_J22 on the mission replay",
            f"mean altitude {a / 1e3 - float(ctx.params['earth_radius_km']):.1f} km, e = {e:.4f}; "
            f"with the configured Cd A/m = {ctx.params['orbit_cd_area_over_mass_m2_kg']} m^2/kg (ref) the replay "
            f"re-enters on {_date(S.mission_history(ctx.params).reentry_utc)} and the zero falls on "
            + (_date(ctx.singularity_uncalibrated[0]) if ctx.singularity_uncalibrated else "no date"))


def _row_singularity_density_kg_m3(ctx: Context) -> tuple[Any, str, str]:
    a300 = (float(ctx.params["earth_radius_km"]) + 300.0) * 1e3
    rho = paper.singularity_density_kg_m3(ctx.params, a300)
    if ctx.singularity is None:
        return rho, "rho = 6 (Izz - Ixx) / (a^2 |N_J22|) at a = R_e + 300 km", "no crossing on the replay"
    when, a, e = ctx.singularity
    pav = S.orbit_averaged_dynamic_pressure_Pa(a, e, ctx.mission_params)
    return (rho, "rho = 6 (Izz - Ixx) / (a^2 |N_J22|) at a = R_e + 300 km",
            f"on the replay the zero falls at orbit-averaged P_d = {pav:.3e} Pa, i.e. rho = {2 * pav * a / paper._mu_m3_s2(ctx.params):.2e} kg/m^3")


def _row_theta_e_before_singularity(ctx: Context) -> tuple[Any, str, str]:
    p = ctx.mission_params
    ixz = float(p["inertia_Ixz_kg_m2"])
    ixz_fig = float(p["paper_Ixz_figures_kg_m2"])
    vals = {d: O.theta_e_deg(p, *ctx.elements(d)[:2]) for d in S.SEED_DATES_FIG4}
    p_fig = p.replace(inertia_Ixz_kg_m2=ixz_fig)
    vals_fig = {d: O.theta_e_deg(p_fig, *ctx.elements(d)[:2]) for d in S.SEED_DATES_FIG4}
    Ixx, Izz = float(p["inertia_Ixx_kg_m2"]), float(p["inertia_Izz_kg_m2"])
    n_b2, n_j22 = paper._aero_pitch(p, ctx.trim_L)
    ixz_crit = -(Izz - Ixx) * n_b2 / abs(n_j22)
    sign = "positive" if all(v > 0 for v in vals.values()) else "negative" if all(v < 0 for v in vals.values()) else "mixed"
    return (sign, f"Eq. 23 (series) on the Fig. 4 dates with the configured Ixz = {ixz:g} kg m^2",
            "theta_e = " + ", ".join(f"{d}: {v:+.2f}" for d, v in vals.items()) + " deg; with Ixz = "
            f"{ixz_fig:g}: " + ", ".join(f"{v:+.2f}" for v in vals_fig.values()) + " deg. The seed's signs "
            f"(positive before, large negative after) need Ixz < {ixz_crit:.2f} kg m^2 = -(Izz - Ixx) N_B2 / |N_J22|")


def _row_sensitivity_density_vs_bias(ctx: Context) -> tuple[Any, str, str]:
    p = ctx.mission_params.replace(inertia_Ixz_kg_m2=float(ctx.params["paper_Ixz_figures_kg_m2"]))
    out: list[tuple[Any, float, float, float]] = []
    for d in ("1980-01-22", "1980-05-04"):
        a, e, _ = ctx.elements(d)
        base = paper.equilibrium_pitch_integral_series_rad(a, e, p)
        dens = paper.equilibrium_pitch_integral_series_rad(a, e, p.replace(
            atmosphere_density_scale=1.1 * float(p["atmosphere_density_scale"])))
        nj = list(p["aero_NJ_m3_rad"])
        nj[4] *= 1.1
        stiff = paper.equilibrium_pitch_integral_series_rad(a, e, p.replace(aero_NJ_m3_rad=nj))
        n0 = list(p["aero_N0_m3"])
        n0[1] *= 1.1
        bias = paper.equilibrium_pitch_integral_series_rad(a, e, p.replace(
            aero_N0_m3=n0, inertia_Ixz_kg_m2=1.1 * float(p["inertia_Ixz_kg_m2"])))
        out.append((d, *(abs(x - base) / abs(base) for x in (dens, stiff, bias))))
    late = out[-1]
    ordering = "density > bias" if min(late[1], late[2]) > late[3] else "bias >= density"
    return (ordering, "relative change of Eq. 23's theta_e for +10% density, +10% |N_J22|, +10% bias torques "
            f"(N_02 and Ixz), Ixz = {p['inertia_Ixz_kg_m2']:g}",
            "; ".join(f"{d}: density {a_:.2f}, stiffness {b_:.2f}, bias {c_:.2f}" for d, a_, b_, c_ in out)
            + ". Early in the mission the bias dominates (elasticity 1); density and stiffness take over only as the "
            "singularity nears (judged here on 1980-05-04)")


def _row_eq23_series_vs_quad_deg(ctx: Context) -> tuple[Any, str, str]:
    p = ctx.mission_params.replace(inertia_Ixz_kg_m2=float(ctx.params["paper_Ixz_figures_kg_m2"]))
    a, e, _ = ctx.elements("1980-01-22")
    s3 = paper.equilibrium_pitch_integral_series_rad(a, e, p, n_terms=(3, 2))
    s_conv = paper.equilibrium_pitch_integral_series_rad(a, e, p, n_terms=(12, 12))
    q = paper.equilibrium_pitch_integral_quad_rad(a, e, p)
    ex = paper.equilibrium_pitch_integral_exact_quad_rad(a, e, p)
    K0 = paper._rho0_K0(a, e, p)[1]
    return (math.degrees(abs(s3 - q)), "|Eq. 23 with the printed series - quad of Eq. 20|, 1980-01-22 mean orbit",
            f"K0 = {K0:.3f}; theta_e: printed series {math.degrees(s3):+.4f}, converged series "
            f"{math.degrees(s_conv):+.6f}, quad {math.degrees(q):+.6f}, quad in time without the seed's "
            f"approximations {math.degrees(ex):+.4f} deg")


def _row_closed_form_vs_nonlinear_deg(ctx: Context) -> tuple[Any, str, str]:
    r = ctx.rollyaw_sim
    worst = max(r["rms_first_orbit_deg"].values())
    return (worst, "RMS over the first orbit of the arc between the closed-form and simulated pitch axis, worst "
            f"boom length; circular {r['altitude_km']:.0f}-km orbit, coils off, pitch bias {r['pitch_bias_deg']:+.3f} deg "
            "(Eq. 23)",
            f"over {r['days']:g} days: " + "; ".join(
                f"L = {k}: {v:.2f} deg (exact solution of Eqs. 29-30: {r['rms_exact_deg'][k]:.2f})"
                for k, v in r["rms_deg"].items())
            + " — the growth is the phase drift from the slow-period difference (next row)")


def _row_closed_form_beat_period_percent(ctx: Context) -> tuple[Any, str, str]:
    r = ctx.rollyaw_sim
    diffs = {k: 100.0 * (v["closed_form"] / v["simulation"] - 1.0) for k, v in r["beat_period_days"].items()}
    worst = max(diffs.values(), key=abs)
    return (worst, "(closed-form 2 pi / (omega_3 - w0)) / (slope of the simulated polar angle about (0, delta_f)) - 1, "
            "worst boom length",
            "; ".join(f"L = {k}: {r['beat_period_days'][k]['closed_form']:.3f} d vs {r['beat_period_days'][k]['simulation']:.3f} d"
                      for k in diffs)
            + f". With the run's own inputs — V_d^2 = {r['wind_factor_Vd2_over_Vsc2']:.4f} V_sc^2 (the seed sets V_d = V_sc) "
            "and the run's mean wheel momentum (" + ", ".join(f"{h:.3f}" for h in r["mean_h_wheel_Nms"].values())
            + " N m s; no dumps in this setting, so it drifts) — Eq. 37 gives "
            + ", ".join(f"{v:.3f}" for v in r["beat_period_sim_inputs_days"].values()) + " d")


_ROWS: dict[str, Callable[[Context], tuple[Any, str, str]]] = {
    k[len("_row_"):]: v for k, v in globals().items() if k.startswith("_row_")}


def _fmt(v: Any) -> str:
    if isinstance(v, datetime):
        return _date(v)
    if isinstance(v, float):
        return f"{v:.4g}" if (abs(v) < 1e-2 or abs(v) >= 1e4) and v != 0 else f"{v:.4f}".rstrip("0").rstrip(".")
    if isinstance(v, (list, tuple)):
        return " - ".join(_fmt(x) for x in v)
    return str(v)


def build_table(ctx: Context, rows: list[dict[str, Any]] | None = None) -> list[Row]:
    """One Row per entry of the seed-number file, in its order."""
    out = []
    for spec in rows or load_seed_numbers():
        fn = _ROWS.get(spec["key"])
        tol = spec["tolerance"]
        tol_text = f"{tol['name']}: {tol['kind']} {tol.get('value', '')}".strip()
        if fn is None:
            out.append(Row(spec["key"], spec["statement"], spec["seed"], spec["unit"], None, "", "not computed",
                           tol_text, "no computation is registered for this key"))
            continue
        try:
            value, method, note = fn(ctx)
        except (ImportError, AttributeError, RuntimeError) as exc:
            out.append(Row(spec["key"], spec["statement"], spec["seed"], spec["unit"], None, "", "not computed",
                           tol_text, f"{type(exc).__name__}: {exc}"))
            continue
        if tol["kind"] == "exact":
            v = "input"
        else:
            v = "agrees" if verdict(spec["seed"], value, tol) else "differs"
        out.append(Row(spec["key"], spec["statement"], spec["seed"], spec["unit"], value, method, v, tol_text,
                       note + ("" if v != "differs" else f" [tolerance: {tol['why'].split(';')[0]}]")))
    return out


def format_table(rows: list[Row]) -> str:
    """Readable text: one block per row."""
    lines = []
    w = max(len(r.key) for r in rows)
    lines.append(f"{'statement':<{w}}  {'seed':>22}  {'project':>22}  verdict")
    lines.append("-" * (w + 60))
    for r in rows:
        unit = f" {r.unit}" if r.unit and r.unit not in ("date",) else ""
        lines.append(f"{r.key:<{w}}  {_fmt(r.seed) + unit:>22}  {_fmt(r.project) + unit:>22}  {r.verdict.upper()}")
        lines.append(f"{'':<{w}}  {r.statement}")
        if r.method:
            lines.append(f"{'':<{w}}  how: {r.method}")
        if r.note:
            lines.append(f"{'':<{w}}  note: {r.note}")
        lines.append(f"{'':<{w}}  tolerance: {r.tolerance}")
    return "\n".join(lines)
