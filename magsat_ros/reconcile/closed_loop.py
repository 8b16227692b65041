"""The slow motion measured in the closed loop: the trim point and the long-motion period of candidate parameter
sets flown by the engine, every candidate a member of one batched ``sim.simulate`` call.

The closed forms (``paper.observables``: Eqs. 36-37 on the orbit-averaged dynamic pressure of a circular orbit)
are the linearized roll/yaw motion. The flight measured the motion itself: where the pitch axis circles (about a
point above NON) and how long a circuit takes. Here each candidate flies the date's elliptic, J2-drifting mean
orbit from the mission replay (``paper.scenarios.params_on_date``) in the seed's Figs. 10-11 setting
(``paper.rollyaw_sim``: the pitch loop closed on the IR scanner and gyro, the wheel holding the bias, coils off,
exponential atmosphere so that a density scale means what it means in the closed forms), with its boom at its own
trim length and its pitch bias at its own Eq. 23 angle, and the motion is measured from the pitch axis's right
ascension and declination relative to NON (``slow_motion``).

``refine`` puts the closed loop into the fit by defect correction: at the fit's point each closed-loop
observation's closed-loop minus closed-form value is added to its closed form (``ReconcileModel.corrections``),
the fit is repeated from there, and the closed loop is flown again at the new point, until the corrections move by
less than ``reconcile_closed_loop_tolerance_sigma`` of the observations' uncertainties. At convergence the fitted
point meets the observations with the closed loop's own values there. The corrections are those of the final
point: profiles and alternative explanations away from it use them as they are (first order in the distance), and
the report flies the nominal, the reconciled and every alternative set in the closed loop, so that each value it
shows for these observations is the closed loop's.

``slow_motion`` averages the trace over one orbit (a boxcar of the orbit period removes the orbital-frequency
loops), then alternates two estimates until they agree: the centre (the mean over the whole slow cycles, the
trim point being its declination) and the period (the unwrapped angle of the pitch axis about the centre, fitted
by a straight line: period = 2 pi / |slope|; its sign is the sense of the motion as seen on the RA/Dec plane).
"""
from __future__ import annotations

import math
from datetime import datetime
from typing import Any, Sequence

import numpy as np

from ..core.errors import ParameterError
from ..core.params import Params
from ..paper import observables as O
from ..paper import scenarios as S
from ..paper.rollyaw_sim import on_date

__all__ = ["CLOSED_LOOP_OBSERVABLES", "slow_motion", "differing_values", "closed_loop_observables",
           "closed_loop_values", "refine"]

# the observables the closed loop measures (the rest are not motions: trim length, equilibrium pitch, a date)
CLOSED_LOOP_OBSERVABLES = ("trim_point_deg", "long_motion_period_days")


def slow_motion(t_s: np.ndarray, ra_rad: np.ndarray, dec_rad: np.ndarray, orbit_period_s: float,
                iterations: int = 4) -> dict[str, Any]:
    """The slow motion of a pitch-axis trace: ``trim_point_deg`` (the centre's declination above NON),
    ``centre_ra_deg``, ``long_period_days``, ``sense`` ("counterclockwise" for an increasing angle on the (RA, Dec)
    plane), ``cycles`` (whole slow cycles the centre is averaged over; 0: less than one cycle, the centre is the
    whole trace's mean and the period is extrapolated from the angle swept)."""
    t = np.asarray(t_s, dtype=float)
    a = np.degrees(np.asarray(ra_rad, dtype=float))
    d = np.degrees(np.asarray(dec_rad, dtype=float))
    if t.size < 3 or not (t[-1] > t[0]):
        raise ParameterError("slow motion: the trace needs at least three samples over a positive span")
    dt = float(np.median(np.diff(t)))
    n = max(int(round(orbit_period_s / dt)), 1)
    if n >= t.size:
        raise ParameterError(f"slow motion: the trace ({(t[-1] - t[0]) / 86400:.2f} d) is shorter than one orbit")
    k = np.ones(n) / n
    A, D, T = (np.convolve(v, k, "valid") for v in (a, d, t / 86400.0))
    use = np.ones(T.size, dtype=bool)
    period, slope, cycles = math.nan, 0.0, 0
    for _ in range(iterations):
        ac, dc = float(A[use].mean()), float(D[use].mean())
        ang = np.unwrap(np.arctan2(D - dc, A - ac))
        slope = float(np.polyfit(T, ang, 1)[0])
        period = 2.0 * math.pi / abs(slope) if slope != 0.0 else math.inf
        cycles = int((T[-1] - T[0]) // period) if math.isfinite(period) else 0
        use = (T - T[0] <= cycles * period) if cycles >= 1 else np.ones(T.size, dtype=bool)
    ac, dc = float(A[use].mean()), float(D[use].mean())
    return {"trim_point_deg": dc, "centre_ra_deg": ac, "long_period_days": period,
            "sense": "counterclockwise" if slope > 0 else "clockwise", "cycles": cycles}


def differing_values(p: Params, reference: Params) -> dict[str, Any]:
    """The keys of ``p`` whose value differs from ``reference``'s, with ``p``'s values as plain Python / YAML
    values (arrays as lists)."""
    out: dict[str, Any] = {}
    for k in p.keys():
        a = p[k]
        b = reference[k] if k in reference else None
        try:
            same = bool(np.all(np.asarray(a) == np.asarray(b)))
        except (TypeError, ValueError):
            same = a == b
        if not same:
            out[k] = _plain(a)
    return out


def _member_settings(p: Params, hist: S.MissionHistory, date: str) -> tuple[Params, float, float]:
    """A candidate on the date's orbit in the closed-form setting; its trim length (m; the configured initial
    length where the yaw bias has no zero) and Eq. 23 pitch bias (deg)."""
    ds = on_date(p, hist, date)
    trim = O.model_trim_length_m(ds.params)
    if not math.isfinite(trim):
        trim = float(ds.params["trim_boom_length_initial_m"])
    return ds.params, trim, math.degrees(ds.theta_e_rad)


def closed_loop_observables(candidates: Sequence[Params], hist: S.MissionHistory, when: datetime,
                            days: float, boom_offset_m: float = 0.0, boom_length_m: float | None = None
                            ) -> list[dict[str, Any]]:
    """Each candidate (a mission-parameter set, ``ReconcileModel.mission_params``) flown ``days`` days on the mean
    orbit of ``when``; one batched simulator call. The boom at each candidate's trim + ``boom_offset_m`` (or at
    ``boom_length_m``). Returns per candidate ``slow_motion``'s fields plus the boom length and pitch bias it flew
    with."""
    from ..sim import simulate

    if not candidates:
        return []
    date = f"{when:%Y-%m-%d}"
    settings = [_member_settings(p, hist, date) for p in candidates]
    Lmax = float(settings[0][0]["trim_boom_length_max_m"])
    settings = [(q, min(max((L if boom_length_m is None else float(boom_length_m)) + boom_offset_m, 0.0), Lmax), b)
                for q, L, b in settings]
    q0 = settings[0][0]
    keys = sorted({k for q, _, _ in settings for k in differing_values(q, q0)})
    over: dict[str, Any] = {k: [_plain(q[k]) for q, _, _ in settings] for k in keys}
    over["trim_boom_length_initial_m"] = [L for _, L, _ in settings]
    over["boom_length_cmd_m"] = [L for _, L, _ in settings]
    over["pitch_bias_deg"] = [b for _, _, b in settings]
    res = simulate(q0, days, seeds=[int(q0["seed"])] * len(settings), member_overrides=over, batch=len(settings),
                   record_every=int(q0["paper_sim_record_every"]))
    period_s = on_date(candidates[0], hist, date).orbit_period_s
    out = []
    for k, (_, L, b) in enumerate(settings):
        m = slow_motion(res.t_s, res.ra_rel_non_rad[k], res.dec_rel_non_rad[k], period_s)
        m.update(boom_length_m=L, pitch_bias_deg=b)
        out.append(m)
    return out


def _plain(v: Any) -> Any:
    return np.asarray(v).tolist() if np.ndim(v) > 0 else (v.item() if hasattr(v, "item") else v)


_FIELD = {"trim_point_deg": "trim_point_deg", "long_motion_period_days": "long_period_days"}


def closed_loop_values(m: Any, xs: Sequence[np.ndarray], days: float) -> list[dict[str, dict[str, Any]]]:
    """The closed-loop observations of ``m`` (a ``ReconcileModel``) for each parameter vector of ``xs``: one batched
    call per distinct (epoch, boom setting) of those observations. Returns per vector {observation: motion},
    the motion's ``value`` being the observable."""
    from .parameters import apply

    obs = [o for o in m.obs.observations if o.observable in CLOSED_LOOP_OBSERVABLES]
    out: list[dict[str, dict[str, Any]]] = [{} for _ in xs]
    if not obs or not xs:
        return out
    cands = [m.mission_params(apply(m.base, m.fit, x)) for x in xs]
    groups: dict[tuple, list[Any]] = {}
    for o in obs:
        key = (o.epoch, float(o.extra.get("boom_offset_m", 0.0)), o.extra.get("boom_length_m"))
        groups.setdefault(key, []).append(o)
    for (when, off, length), members in groups.items():
        res = closed_loop_observables(cands, m.history, when, days, off,
                                      None if length is None else float(length))
        for j, r in enumerate(res):
            for o in members:
                out[j][o.name] = dict(r, value=float(r[_FIELD[o.observable]]))
    return out


def refine(m: Any, x: np.ndarray, days: float, iterations: int, tol_sigma: float, max_nfev: int,
           progress: Any = lambda _m: None) -> tuple[Any, list[dict[str, Any]]]:
    """Defect correction of the module doc from the closed-form fit's point ``x``; ``m.corrections`` is left at
    the final point's. Returns the final ``fit.FitResult`` and the record of every iteration (point, closed-loop
    and closed-form values, the corrections and how far they moved, in the observations' uncertainties)."""
    from . import fit as F

    obs = {o.name: o for o in m.obs.observations if o.observable in CLOSED_LOOP_OBSERVABLES}
    rec: list[dict[str, Any]] = []
    best = F.fit(m, x0=x, free=[], max_nfev=max_nfev)
    for it in range(max(int(iterations), 1)):
        progress(f"closed loop: {len(obs)} observations flown at the fit's point (iteration {it + 1})")
        cl = closed_loop_values(m, [best.x], days)[0]
        ev = m.evaluate(best.x, corrected=False)
        corr, moved = {}, 0.0
        for name, o in obs.items():
            closed_form = ev.values[name]
            # a motion the run cannot measure (no slow rotation at all) leaves the closed form as it is
            corr[name] = cl[name]["value"] - closed_form if math.isfinite(cl[name]["value"]) else 0.0
            moved = max(moved, abs(o.delta(closed_form + corr[name], closed_form + m.corrections.get(name, 0.0))))
        rec.append({"x": best.x.tolist(), "chi2_closed_form_corrected": best.chi2,
                    "closed_loop": {n: cl[n]["value"] for n in obs},
                    "closed_form": {n: ev.values[n] for n in obs},
                    "corrections": corr, "moved_sigma": moved})
        m.corrections = corr
        if moved < tol_sigma:
            break
        best = F.fit(m, x0=best.x, max_nfev=max_nfev)
    best = F.fit(m, x0=best.x, free=[], max_nfev=max_nfev)
    return best, rec
