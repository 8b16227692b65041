"""The parameters `magsat reconcile` may fit: the effect library's continuous keys (config/effects.yaml, each with
its physical prior) and the coefficients `magsat paper`'s rows name as the alternative explanation of their own
disagreement (N03 and N_L3 of the trim row, N_J33 of the slow-period row; priors in config/tools.yaml).

A prior is a hard bound of the fit (scipy least_squares' box), not a penalty: the library states ranges an effect
can plausibly take, not a most likely value inside them. Model-form effects (discrete switches) are not fitted.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from ..core.errors import ParameterError
from ..core.params import Params

__all__ = ["FitParam", "library_parameters", "select_parameters", "apply", "ROW_PARAMETERS"]

#: the coefficients the paper rows name: (name, key, index, prior key, which row)
ROW_PARAMETERS = (
    ("aero_N03", "aero_N0_m3", 2, "reconcile_prior_aero_N03_m3", "trim-boom row: trim at 4.7 m needs N03 = 0.345 m^3"),
    ("aero_NL3", "aero_NL_m", 2, "reconcile_prior_aero_NL3_m", "trim-boom row: or N_L3 = -0.0344 m"),
    ("aero_NJ33", "aero_NJ_m3_rad", 8, "reconcile_prior_aero_NJ33_m3_rad",
     "slow-period row: 5 days needs P_d |N_J33| 0.38 x as large"),
)


@dataclass(frozen=True)
class FitParam:
    """One fitted scalar: a config key (or one element of an array key), its start value and prior bounds."""

    name: str            # what the report calls it (the key, or aero_N03 etc.)
    effect: str          # the library effect (or the row-named coefficient) it belongs to
    key: str
    index: int | None
    start: float
    lo: float
    hi: float
    source: str
    nominal: float = float("nan")   # the configured value (the start is it clipped into the prior)

    @property
    def width(self) -> float:
        return self.hi - self.lo


def library_parameters(base: Params, library: Mapping[str, Any] | None = None) -> list[FitParam]:
    """Every continuous key of the effect library plus the row-named coefficients, started at ``base``'s value
    (clipped into the prior)."""
    from ..diagnosis.effects import load_effects

    lib = load_effects() if library is None else library
    out = []
    for eff in lib.values():
        if eff.kind != "parameter":
            continue
        for k in eff.keys:
            v = min(max(float(base[k.key]), k.prior[0]), k.prior[1])
            out.append(FitParam(k.key, eff.name, k.key, None, v, k.prior[0], k.prior[1], eff.source,
                                float(base[k.key])))
    for name, key, idx, prior_key, why in ROW_PARAMETERS:
        lo, hi = (float(x) for x in base[prior_key])
        v = min(max(float(base[key][idx]), lo), hi)
        out.append(FitParam(name, name, key, idx, v, lo, hi, f"{why}; prior {prior_key} (config/tools.yaml)",
                            float(base[key][idx])))
    return out


def select_parameters(all_params: Sequence[FitParam], names: Sequence[str] | None) -> list[FitParam]:
    """The parameters of the named effects (library names, their keys, or aero_N03 / aero_NL3 / aero_NJ33);
    all of them when ``names`` is None."""
    if not names:
        return list(all_params)
    known = sorted({p.effect for p in all_params} | {p.name for p in all_params})
    out = []
    for n in names:
        got = [p for p in all_params if n in (p.effect, p.name)]
        if not got:
            raise ParameterError(f"--effects: {n!r} is not a continuous library effect or row coefficient "
                                 f"(known: {', '.join(known)})")
        out += [p for p in got if p not in out]
    return out


def apply(base: Params, params: Sequence[FitParam], values: Sequence[float]) -> Params:
    """``base`` with each fitted parameter set to its value (array keys element-wise)."""
    over: dict[str, Any] = {}
    for p, v in zip(params, values):
        if p.index is None:
            over[p.key] = float(v)
        else:
            arr = list(over.get(p.key, base[p.key]))
            arr[p.index] = float(v)
            over[p.key] = arr
    return base.replace(**over) if over else base
