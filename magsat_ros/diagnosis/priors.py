"""Priors in the verdict: an effect fitted beyond its prior is named so, with its value and its prior.

The nonlinear selection (``selection``) fits each candidate within its prior first and widens the bound of one
that ends on it (``prior_widen`` times the prior's width); the widened fit that is kept, and passes the lack-of-fit
rule, is reported as "effect X, beyond its prior". A fit still on the widened bound is not credible and never
reaches the verdict.
"""
from __future__ import annotations

from typing import Any, Mapping

from .effects import Effect

__all__ = ["beyond_prior", "beyond_prior_verdict"]


def beyond_prior(fit: Mapping[str, Any], eff: Effect) -> dict[str, Any] | None:
    """The keys of a fitted effect outside its prior (value and prior per key), or None if all are inside."""
    if eff.kind != "parameter":
        return None
    out = {}
    for p, val, (lo, hi) in zip(fit["params"], fit["value"], eff.priors):
        if val < lo or val > hi:
            out[p] = {"value": float(val), "prior": [float(lo), float(hi)]}
    return out or None


def beyond_prior_verdict(v: dict[str, Any], fits: Mapping[str, Mapping[str, Any]],
                         library: Mapping[str, Effect]) -> dict[str, Any]:
    """Mark the verdict's effects fitted beyond their priors ("effect X, beyond its prior")."""
    if v.get("kind") not in ("single", "pair", "ambiguous"):
        return v
    marks = {}
    for n in v.get("effects", []):
        if n in fits and n in library:
            b = beyond_prior(fits[n], library[n])
            if b:
                marks[n] = b
    if not marks:
        return v
    v = dict(v)
    v["beyond_prior"] = marks
    if v["kind"] == "single":
        v["verdict"] = f"{v['verdict']}, beyond its prior"
    else:
        v["verdict"] = f"{v['verdict']} ({' and '.join(marks)} beyond {'its' if len(marks) == 1 else 'their'} prior)"
    detail = "; ".join(f"{p} = {m['value']:.4g} (prior [{m['prior'][0]:.4g}, {m['prior'][1]:.4g}])"
                       for b in marks.values() for p, m in b.items())
    v["prior_detail"] = detail
    return v
