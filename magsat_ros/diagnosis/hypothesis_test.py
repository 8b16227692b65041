"""Two hypotheses whose signatures are alike on the data, told apart by a parametric bootstrap of their cost gap.

Two effects whose signatures are nearly collinear (e.g. the two boom-length laws at one boom length) differ only in
what is left after each has been fitted. The nonlinear comparison (``selection``) takes the better-fitting one,
but its cost gap T = 2 (cost_Y - cost_X) is not centred on zero when the flight comes from X: the flight's noise
acts through the closed loop, and the expected-value arcs restart from states estimated on noisy telemetry, so
each hypothesis fitted to X's data leaves a bias of its own, and the wrong law can fit better by tens of units.

The test is the parametric bootstrap of a non-nested comparison (Williams 1970, after Cox 1962): flights are
generated under each hypothesis at its own fit (``Diagnoser.replicates``: the closed loop with the model's noise,
as the flight was made), each replicate is fitted by both hypotheses as the flight is (arcs restarted from its own
estimated states, one Gauss-Newton step from each fit, the flight fit's noise models), and T's distribution under
each hypothesis is compared with the flight's T. A hypothesis under which the flight's T is an outlier
(|T - mean| / (sd sqrt(1 + 1/B)) above the t(B - 1) quantile at 1 - alpha / 2) is rejected. One of the two
rejected: the other is the test's ``decision``; neither: "ambiguous"; both: None. (The diagnosis uses only the
non-rejection of the competitor: ``pipeline._pair_test``.)
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

if TYPE_CHECKING:
    from . import stats
    from .model import Diagnoser, Theta

__all__ = ["bootstrap_pair_test", "collinear_competitor", "decide"]


def collinear_competitor(d: "Diagnoser", nl_sel: Mapping[str, Any], rho_of: Any, threshold: float) -> str | None:
    """The best's closest competitor among the credible, significant candidates of the nonlinear comparison whose
    signatures are collinear with the best's (canonical correlation ``rho_of(name)`` above ``threshold``): the
    lowest penalized cost among them; both parameter effects; None if there is none."""
    best = nl_sel.get("best")
    if not best or d.library[best].kind != "parameter":
        return None
    rows = [t for t in nl_sel.get("candidates", []) if t["effect"] != best and t["credible"] and t["significant"]
            and d.library[t["effect"]].kind == "parameter"]
    close = sorted((float(t["penalized_cost"]), t["effect"]) for t in rows if float(rho_of(t["effect"])) > threshold)
    return close[0][1] if close else None


def _ss(d: "Diagnoser", name: str, sig: Sequence[Any], nominal: Sequence[np.ndarray],
        ar: Sequence["stats.ArModel"], data: Sequence[np.ndarray] | None) -> float:
    """Twice the whitened cost left after one Gauss-Newton step in ``name``'s parameters (nuisance per arc)."""
    from .refit import replicate_fit
    return float(replicate_fit(d, sig, nominal, [k.key for k in d.library[name].keys], ar, data).ss_resid)


def bootstrap_pair_test(d: "Diagnoser", x: str, y: str, thetas: Mapping[str, "Theta"],
                        ar: Sequence["stats.ArModel"], n_rep: int, alpha: float) -> dict[str, Any]:
    """The test of the module doc for the comparison's best ``x`` and its collinear competitor ``y`` at their fits
    ``thetas``. Returns T on the flight, T's mean and sd under each hypothesis, each one's z and whether it is
    rejected, and ``decision``: x, y, "ambiguous" or None (nothing concluded)."""
    names = (x, y)
    pids = {n: [k.key for k in d.library[n].keys] for n in names}
    sig = {n: d.run_all(d.train, thetas[n], pids[n], f"hypothesis test: signatures of {n}") for n in names}
    t_obs = (_ss(d, y, sig[y], [r.nominal for r in sig[y]], ar, None)
             - _ss(d, x, sig[x], [r.nominal for r in sig[x]], ar, None))
    t_under = {}
    for gen in names:
        reps = d.replicates(thetas[gen], n_rep)
        nominal = {n: [d.run_nominal([r[0][k] for r in reps], thetas[n]) for k in range(len(d.train))]
                   for n in names}
        t_under[gen] = np.array([_ss(d, y, sig[y], [nominal[y][k][b] for k in range(len(d.train))], ar, data)
                                 - _ss(d, x, sig[x], [nominal[x][k][b] for k in range(len(d.train))], ar, data)
                                 for b, (_, data) in enumerate(reps)])
    return decide(x, y, t_obs, t_under, alpha)


def decide(x: str, y: str, t_obs: float, t_under: Mapping[str, np.ndarray], alpha: float) -> dict[str, Any]:
    """The decision of the module doc from the flight's gap ``t_obs`` and the replicates' gaps under each
    hypothesis (``t_under[x]``, ``t_under[y]``): z = (t_obs - mean) / (sd sqrt(1 + 1/B)), the studentized
    distance of a new draw from B draws (a prediction interval: t(B - 1) for normal gaps), rejected where |z|
    exceeds the t(B - 1) quantile at 1 - alpha / 2."""
    from scipy import stats as sst
    out: dict[str, Any] = {"hypotheses": [x, y], "t_flight": float(t_obs)}
    rejected = {}
    for gen in (x, y):
        ts = np.asarray(t_under[gen], dtype=float)
        crit = float(sst.t.ppf(1.0 - alpha / 2.0, max(ts.size - 1, 1)))
        mean = float(ts.mean())
        sd = float(ts.std(ddof=1)) if ts.size > 1 else math.nan
        z = (t_obs - mean) / (sd * math.sqrt(1.0 + 1.0 / ts.size)) if sd > 0 else \
            (0.0 if t_obs == mean else math.inf)
        rejected[gen] = bool(abs(z) > crit)
        out[f"under_{gen}"] = {"t_mean": mean, "t_sd": sd, "z": float(z), "z_crit": crit, "replicates": int(ts.size),
                               "rejected": rejected[gen]}
    if rejected[x] and rejected[y]:
        out["decision"] = None
    elif rejected[y]:
        out["decision"] = x
    elif rejected[x]:
        out["decision"] = y
    else:
        out["decision"] = "ambiguous"
    return out
