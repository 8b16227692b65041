"""The flight observations (config/flight_observations.yaml): loading, validation, and each one's residual.

A residual is in units of the observation's uncertainty: (model - value) / sigma for "about X" (sigma widened by
the model's change over ``epoch_sigma_days`` where the date itself is uncertain), ln(model / X) / ln(factor) for
"of the order of X" (a log-normal band), and the distance outside [lo, hi] over ``edge`` for a range. A bad file
(an unknown observable, a unit that is not the observable's, a date outside the mission, a malformed
uncertainty) raises ``ParameterError`` naming the observation and what is wrong: one line, exit 2 at the CLI.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any, Mapping


from ..core.errors import ParameterError
from ..core.params import Params, config_dir, parse_utc
from ..core.yamlfile import read_yaml

__all__ = ["Observation", "Probe", "ObservationSet", "load_observations", "observations_path", "OBSERVABLE_UNITS",
           "about_sigma"]

#: every observable the model computes, with its unit (magsat_ros/reconcile/model.py computes each)
OBSERVABLE_UNITS = {"trim_boom_length_m": "m", "long_motion_period_days": "d", "trim_point_deg": "deg",
                    "theta_e_deg": "deg", "singularity_date": "date", "orbital_loop_radius_deg": "deg"}
KINDS = ("about", "order_of", "interval")


def observations_path() -> Path:
    return config_dir() / "flight_observations.yaml"


@dataclass(frozen=True)
class Observation:
    """One flight observation and how far the model may be from it."""

    name: str
    observable: str
    unit: str
    kind: str                          # about | order_of | interval
    value: float | None                # about, order_of (dates: days since the mission start)
    lo: float | None                   # interval
    hi: float | None
    sigma: float | None                # about
    factor: float | None               # order_of
    edge: float | None                 # interval
    epoch: datetime
    epoch_sigma_days: float = 0.0
    span: tuple[datetime, datetime] | None = None
    source: str = ""
    extra: Mapping[str, Any] = field(default_factory=dict)   # boom_offset_m / boom_length_m / psi_altitude

    def residual(self, model: float, slope_per_day: float = 0.0) -> float:
        """The model's miss in units of the uncertainty (signed; 0 inside an interval)."""
        if not math.isfinite(model):
            return 1e3
        if self.kind == "about":
            s = math.hypot(float(self.sigma), slope_per_day * self.epoch_sigma_days)
            return (model - float(self.value)) / s
        if self.kind == "order_of":
            if model <= 0.0:
                return -1e3
            return math.log(model / float(self.value)) / math.log(float(self.factor))
        lo, hi = float(self.lo), float(self.hi)
        return (model - hi) / float(self.edge) if model > hi else (model - lo) / float(self.edge) if model < lo else 0.0

    def delta(self, v1: float, v0: float) -> float:
        """The change from model value v0 to v1 in this observation's units of uncertainty, as if outside any range
        (so a range observation still shows what moves it): / sigma, / edge, or in log space / ln(factor)."""
        if self.kind == "order_of":
            return math.log(v1 / v0) / math.log(float(self.factor)) if v1 > 0 and v0 > 0 else math.nan
        return (v1 - v0) / float(self.sigma if self.kind == "about" else self.edge)

    def describe(self) -> str:
        """The seed's value with its uncertainty, in words."""
        u = "" if self.unit == "date" else f" {self.unit}"
        if self.kind == "about":
            extra = f", date +-{self.epoch_sigma_days:g} d" if self.epoch_sigma_days else ""
            return f"{self.value:g} +- {self.sigma:g}{u}{extra}"
        if self.kind == "order_of":
            return f"{self.value:g}{u} x/÷ {self.factor:g}"
        return f"[{self.lo:g}, {self.hi:g}]{u} (edge {self.edge:g})"


@dataclass(frozen=True)
class Probe:
    """A candidate observation (not fitted): what would separate two explanations."""

    name: str
    observable: str
    unit: str
    accuracy: float
    epoch: datetime
    source: str = ""
    extra: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ObservationSet:
    observations: tuple[Observation, ...]
    probes: tuple[Probe, ...]
    mission_start: datetime
    path: str


def about_sigma(value: Any, fraction: float) -> float:
    """``fraction`` of one unit of the last quoted digit of ``value`` (4.7 -> 0.05 for 0.5, 5 -> 0.5)."""
    text = repr(value) if isinstance(value, float) else str(value)
    if "e" in text.lower():
        raise ParameterError(f"'about' needs a plainly written number, got {text!r} (give sigma explicitly)")
    decimals = len(text.split(".")[1]) if "." in text else 0
    return fraction * 10.0 ** (-decimals)


def _date(v: Any, where: str, lo: datetime, hi: datetime) -> datetime:
    try:
        d = parse_utc(str(v))
    except ValueError:
        raise ParameterError(f"{where}: {v!r} is not a date (YYYY-MM-DD)") from None
    if not lo <= d <= hi:
        raise ParameterError(f"{where}: {d:%Y-%m-%d} is outside the mission ({lo:%Y-%m-%d}..{hi:%Y-%m-%d})")
    return d


def _num(v: Any, where: str, positive: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise ParameterError(f"{where}: {v!r} is not a number")
    if positive and float(v) <= 0.0:
        raise ParameterError(f"{where}: {v!r} must be > 0")
    return float(v)


def _common(spec: Any, where: str, lo: datetime, hi: datetime) -> tuple[str, str, datetime, dict[str, Any]]:
    if not isinstance(spec, dict):
        raise ParameterError(f"{where}: expected a mapping")
    obs = spec.get("observable")
    if obs not in OBSERVABLE_UNITS:
        raise ParameterError(f"{where}: unknown observable {obs!r} (known: {', '.join(OBSERVABLE_UNITS)})")
    unit = spec.get("unit")
    if unit != OBSERVABLE_UNITS[obs]:
        raise ParameterError(f"{where}: unit {unit!r} is not the unit of {obs} ({OBSERVABLE_UNITS[obs]!r})")
    if "epoch" not in spec:
        raise ParameterError(f"{where}: needs an epoch (the date whose orbit the model is evaluated on)")
    epoch = _date(spec["epoch"], f"{where}: epoch", lo, hi)
    extra: dict[str, Any] = {k: _num(spec[k], f"{where}: {k}") for k in ("boom_offset_m", "boom_length_m")
                             if k in spec}
    if "psi_altitude" in spec:
        if obs != "trim_point_deg" or spec["psi_altitude"] not in ("mean", "perigee"):
            raise ParameterError(f"{where}: psi_altitude is 'mean' or 'perigee', and only for trim_point_deg")
        extra["psi_altitude"] = spec["psi_altitude"]
    return obs, unit, epoch, extra


def _observation(spec: Any, where: str, lo: datetime, hi: datetime, settings: Mapping[str, Any]) -> Observation:
    obs, unit, epoch, extra = _common(spec, where, lo, hi)
    unc = spec.get("uncertainty")
    if not isinstance(unc, dict) or unc.get("kind") not in KINDS:
        raise ParameterError(f"{where}: uncertainty needs kind in {', '.join(KINDS)}")
    kind, value = unc["kind"], spec.get("value")
    span = None
    if "span" in spec:
        s = spec["span"]
        if not isinstance(s, list) or len(s) != 2:
            raise ParameterError(f"{where}: span must be [from, to]")
        span = (_date(s[0], f"{where}: span", lo, hi), _date(s[1], f"{where}: span", lo, hi))
    v = lo_v = hi_v = sigma = factor = edge = None
    if kind == "interval":
        if not isinstance(value, list) or len(value) != 2:
            raise ParameterError(f"{where}: an interval observation needs value [lo, hi]")
        if unit == "date":
            lo_v, hi_v = ((_date(x, f"{where}: value", lo, hi) - lo).total_seconds() / 86400.0 for x in value)
        else:
            lo_v, hi_v = (_num(x, f"{where}: value") for x in value)
        if not lo_v < hi_v:
            raise ParameterError(f"{where}: value [lo, hi] needs lo < hi")
        edge = _num(unc.get("edge"), f"{where}: uncertainty edge", positive=True)
    else:
        if unit == "date":
            raise ParameterError(f"{where}: a date observation needs kind interval")
        v = _num(value, f"{where}: value", positive=(kind == "order_of"))
        if kind == "about":
            sigma = (_num(unc["sigma"], f"{where}: uncertainty sigma", positive=True) if "sigma" in unc
                     else about_sigma(value, float(settings["reconcile_about_fraction_of_digit"])))
        else:
            factor = _num(unc.get("factor", settings["reconcile_order_of_factor"]), f"{where}: factor", True)
            if factor <= 1.0:
                raise ParameterError(f"{where}: factor {factor:g} must be > 1")
    esd = _num(unc.get("epoch_sigma_days", 0.0), f"{where}: epoch_sigma_days")
    return Observation(str(spec.get("name", where)), obs, unit, kind, v, lo_v, hi_v, sigma, factor, edge, epoch,
                       esd, span, str(spec.get("source", "")), extra)


def load_observations(path: str | Path | None, settings: Params) -> ObservationSet:
    """Read and validate the observation file (default config/flight_observations.yaml)."""
    p = Path(path) if path is not None else observations_path()
    doc = read_yaml(p, ParameterError, "observation file")
    if not isinstance(doc, dict) or not isinstance(doc.get("observations"), list) or not doc["observations"]:
        raise ParameterError(f"{p}: expected a mapping with a non-empty 'observations' list")
    lo, hi = parse_utc(settings["reconcile_mission_start_utc"]), parse_utc(settings["reconcile_mission_end_utc"])
    obs = [_observation(s, f"{p}: observation {s.get('name', i) if isinstance(s, dict) else i!r}", lo, hi, settings)
           for i, s in enumerate(doc["observations"])]
    probes = []
    for i, s in enumerate(doc.get("probes") or []):
        where = f"{p}: probe {s.get('name', i) if isinstance(s, dict) else i!r}"
        o, unit, epoch, extra = _common(s, where, lo, hi)
        if unit == "date":
            raise ParameterError(f"{where}: a probe must be a number, not a date")
        probes.append(Probe(str(s.get("name", where)), o, unit, _num(s.get("accuracy"), f"{where}: accuracy", True),
                            epoch, str(s.get("source", "")), extra))
    names = [o.name for o in obs] + [q.name for q in probes]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ParameterError(f"{p}: names must be unique, repeated: {', '.join(dup)}")
    return ObservationSet(tuple(obs), tuple(probes), lo, str(p))
