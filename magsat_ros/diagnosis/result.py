"""The diagnosis report as typed records: what ``diagnose`` returns and ``magsat diagnose --json`` prints
(``DiagnosisReport.to_dict``). docs/DIAGNOSIS.md describes every field.

The top level and the parts every reader uses (the flight summary, the verdict, the cost) are dataclasses; the
per-channel tables of "where", the ranking and fits of "which" and the shrinkage tables stay mappings of plain
values, keyed by channel and effect names that depend on the flight and the library.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, Mapping

__all__ = ["FlightSummary", "Verdict", "Cost", "DiagnosisReport", "VERDICT_KINDS"]

# "none": no significant gap; "single" / "pair": one or two library effects; "ambiguous": two that the data
# cannot tell apart; "not_explained": a structured residual no credible library effect accounts for
VERDICT_KINDS = ("none", "single", "pair", "ambiguous", "not_explained")


@dataclass
class FlightSummary:
    """The flight as the diagnosis used it: span, training and held-out days, arcs, bin width."""

    source: str
    epoch_utc: str
    span_days: float
    train_days: float
    holdout_days: float
    arcs_train: int
    arcs_holdout: int
    arcs_available: list[int]
    arc_orbits: int
    bin_s: float
    orbit_period_min: float


@dataclass
class Verdict:
    """One verdict. ``verdict`` is the sentence a user reads; ``kind`` one of VERDICT_KINDS; ``effects`` the
    library effects it names (best first). The other fields appear where they apply."""

    verdict: str
    kind: str
    effects: list[str] = field(default_factory=list)
    separate_with: str | None = None         # ambiguous: the measurement that would separate the two
    collinearity: float | None = None        # ambiguous: canonical correlation of the two signatures
    where: list[str] | None = None           # not explained: channels with a structured residual left
    detail: str | None = None                # not explained: why
    partial_fit: list[str] | None = None     # not explained: the effects that fit part of it
    rejected_verdict: str | None = None      # not explained by the misfit check: the verdict it replaced
    beyond_prior: Any = None                 # the named effects fitted beyond their prior, with value and prior
    prior_detail: str | None = None
    unseparated: dict[str, str] | None = None  # pair: a named effect this flight cannot tell from another (its
                                               # alternative, ``separated_by`` in the library)

    def __post_init__(self) -> None:
        if self.kind not in VERDICT_KINDS:
            raise ValueError(f"verdict kind {self.kind!r} is not one of {', '.join(VERDICT_KINDS)}")

    @classmethod
    def from_mapping(cls, v: Mapping[str, Any]) -> "Verdict":
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(v) - names)
        if unknown:
            raise ValueError(f"verdict field(s) {', '.join(unknown)} are not part of Verdict")
        return cls(**dict(v))

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"verdict": self.verdict, "kind": self.kind}
        if self.effects or self.kind in ("single", "pair", "ambiguous"):
            out["effects"] = list(self.effects)
        for f in fields(self):
            if f.name not in out and f.name != "effects" and getattr(self, f.name) is not None:
                out[f.name] = getattr(self, f.name)
        return out


@dataclass
class Cost:
    wall_s: float
    simulator_calls: int
    member_steps: int


@dataclass
class DiagnosisReport:
    """Where the gap lies (``where``), which effect causes it (``which``, ``verdict``), how far it shrinks on the
    held-out arcs (``shrinkage``; ``oracle_shrinkage`` with the true effect, when the truth is known)."""

    flight: FlightSummary
    noise: dict[str, Any]
    where: dict[str, Any]
    which: dict[str, Any]
    verdict: Verdict
    shrinkage: dict[str, Any] | None
    oracle_shrinkage: dict[str, Any] | None
    cost: Cost
    model: str | None = None                       # the nominal model file diagnosed against
    figures: list[str] | None = None               # PNG files written (--figures)
    experiment_check: dict[str, Any] | None = None  # --experiment-check: the realized separation
    experiment: dict[str, Any] | None = None        # --propose-experiment: the plan that separates the rivals
    traces: dict[str, Any] | None = field(default=None, repr=False)  # series behind the figures (not in JSON)

    @property
    def fits(self) -> dict[str, Any]:
        """The fitted effects, each with value, sigma, 90% interval and prior."""
        return dict(self.which.get("fit") or {})

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (``magsat diagnose --json``)."""
        out: dict[str, Any] = {
            "flight": dict(self.flight.__dict__), "noise": self.noise, "where": self.where, "which": self.which,
            "verdict": self.verdict.to_dict(), "shrinkage": self.shrinkage, "oracle_shrinkage": self.oracle_shrinkage,
            "cost": dict(self.cost.__dict__)}
        for k in ("model", "figures", "experiment_check", "experiment"):
            if getattr(self, k) is not None:
                out[k] = getattr(self, k)
        return out
