"""The model side of the reconciliation: every observation's observable computed for a candidate parameter set by
the functions `magsat paper`'s rows use (magsat_ros/paper/observables.py), on the mean orbit of its epoch.

The mission replay (mean elements from launch to reentry, drag decay with Cd A/m calibrated to the observed
reentry date, ``paper.scenarios.calibrated_decay_params``) is computed once. A candidate's density scale s does not
change it: the decay depends on density only through s x Cd A/m (``core.orbit.drag_decay_rates``), so recalibrating
to the same reentry date gives Cd A/m / s and the same elements (test/reconcile checks this on the replay itself).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import datetime, timedelta
from functools import cached_property
from typing import Any, Callable, Sequence

import numpy as np

from ..core.params import Params
from ..paper import equations as paper
from ..paper import observables as O
from ..paper import scenarios as S
from .observations import Observation, ObservationSet, Probe
from .parameters import FitParam, apply

__all__ = ["ReconcileModel", "Evaluation"]


@dataclass(frozen=True)
class Evaluation:
    params: Params
    values: dict[str, float]          # observation and probe name -> model value (dates: days since mission start)
    residuals: np.ndarray             # one per observation, in units of its uncertainty

    @property
    def chi2(self) -> float:
        return float(np.sum(self.residuals ** 2))


class ReconcileModel:
    """Observables of ``base`` with the fitted parameters ``fit`` replaced by candidate values."""

    def __init__(self, base: Params, fit: Sequence[FitParam], obs: ObservationSet,
                 progress: Callable[[str], None] = lambda _m: None) -> None:
        self.base = base
        self.fit = list(fit)
        self.obs = obs
        self.progress = progress
        self.n_eval = 0
        self._trim_memo: tuple[Any, float] = (None, math.nan)
        # observation name -> closed-loop minus closed-form value at the last closed-loop point
        # (``closed_loop.refine``): added to the closed form, so the fit meets the closed loop there
        self.corrections: dict[str, float] = {}

    def restricted(self, fit: Sequence[FitParam], obs: ObservationSet | None = None,
                   base: Params | None = None) -> "ReconcileModel":
        """The same model and its replay (computed once) fitting ``fit`` to ``obs``; ``base`` may change settings
        that do not touch the orbit decay (the fit's own settings)."""
        out = ReconcileModel(self.base if base is None else base, fit, self.obs if obs is None else obs, self.progress)
        out.__dict__["_decay"] = self._decay
        out.n_eval = self.n_eval
        out.corrections = dict(self.corrections)
        return out

    @cached_property
    def _decay(self) -> tuple[Params, S.MissionHistory]:
        self.progress("calibrating the orbit decay to the reentry date and replaying the mission")
        mp, _ = S.calibrated_decay_params(self.base)
        return mp, S.mission_history(mp)

    @property
    def history(self) -> S.MissionHistory:
        return self._decay[1]

    @property
    def ballistic_product(self) -> float:
        """Calibrated Cd A/m times the density scale (what the decay depends on), m^2/kg."""
        mp = self._decay[0]
        return float(mp["orbit_cd_area_over_mass_m2_kg"]) * float(mp["atmosphere_density_scale"])

    def mission_params(self, p: Params) -> Params:
        return p.replace(orbit_cd_area_over_mass_m2_kg=self.ballistic_product / float(p["atmosphere_density_scale"]))

    def elements(self, when: datetime) -> tuple[float, float]:
        from ..core.errors import ParameterError

        try:
            a, e, _ = S.elements_on(self.history, when)
        except ValueError as exc:
            raise ParameterError(f"{exc} (an epoch must fall before the replay's reentry)") from None
        return a, e

    def day(self, when: datetime) -> float:
        return (when - self.obs.mission_start).total_seconds() / 86400.0

    # ------------------------------------------------------------------------------------------ observables
    def observable(self, name: str, p: Params, when: datetime, extra: Any) -> float:
        """The model's value of observable ``name`` on the mean orbit of ``when`` (dates: days since the start)."""
        if name == "trim_boom_length_m":
            return self._trim(p)
        if name == "singularity_date":
            return self._singularity_day(p)
        a, e = self.elements(when)
        trim = self._trim(p)
        L = float(p["trim_boom_length_initial_m"]) if not math.isfinite(trim) else trim
        if "boom_length_m" in extra:
            L = float(extra["boom_length_m"])
        L += float(extra.get("boom_offset_m", 0.0))
        if name == "long_motion_period_days":
            return O.long_motion_period_days(p, a, e, L)
        if name == "trim_point_deg":
            return O.trim_point_deg(p, a, e, L, extra.get("psi_altitude") == "perigee")
        if name == "orbital_loop_radius_deg":
            return O.orbital_loop_radius_deg(p, a, e, L)
        if name == "theta_e_deg":
            # the flight's equilibrium pitch is the commanded bias that the IR-referenced loop holds: the true
            # equilibrium plus the IR scanner's pitch bias
            return O.theta_e_deg(p, a, e) + float(p["ir_pitch_bias_deg"])
        raise KeyError(name)

    def _trim(self, p: Params) -> float:
        if self._trim_memo[0] is not p:
            self._trim_memo = (p, O.model_trim_length_m(p))
        return float(self._trim_memo[1])

    def _singularity_day(self, p: Params) -> float:
        h = self.history
        s = O.singularity(h, p)
        if s is not None:
            return self.day(s[0])
        # no crossing: before the replay (already past it at launch) or after reentry; the nearer end stands in
        first = paper.eq23_denominator(float(h.a_m[0]), float(h.e[0]), p)
        return self.day(h.epoch if first > 0 else h.reentry_utc)

    def _value_and_slope(self, o: Observation | Probe, p: Params) -> tuple[float, float]:
        v = self.observable(o.observable, p, o.epoch, o.extra)
        if isinstance(o, Observation) and o.epoch_sigma_days > 0:
            d = timedelta(days=1.0)
            up = self.observable(o.observable, p, o.epoch + d, o.extra)
            dn = self.observable(o.observable, p, o.epoch - d, o.extra)
            return v, (up - dn) / 2.0
        return v, 0.0

    def evaluate(self, x: Sequence[float], probes: bool = False, corrected: bool = True) -> Evaluation:
        """All observations (and the probes) for the fitted parameters at ``x``; ``corrected`` off: without the
        closed-loop ``corrections`` (the closed forms alone)."""
        self.n_eval += 1
        p = self.mission_params(apply(self.base, self.fit, x))
        values: dict[str, float] = {}
        res = []
        for o in self.obs.observations:
            v, slope = self._value_and_slope(o, p)
            if corrected:
                v += self.corrections.get(o.name, 0.0)
            values[o.name] = v
            res.append(o.residual(v, slope))
        if probes:
            for q in self.obs.probes:
                values[q.name] = self.observable(q.observable, p, q.epoch, q.extra)
        return Evaluation(p, values, np.asarray(res, dtype=float))

    def start(self) -> np.ndarray:
        """The fit's starting point: the configured values clipped into the priors."""
        return np.array([q.start for q in self.fit], dtype=float)

    def nominal(self) -> np.ndarray:
        """The configured values themselves (possibly outside a prior): what the nominal column shows."""
        return np.array([q.start if np.isnan(q.nominal) else q.nominal for q in self.fit], dtype=float)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([q.lo for q in self.fit]), np.array([q.hi for q in self.fit])
