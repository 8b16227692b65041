"""The joint fit: weighted least squares of the chosen parameters to every observation at once.

Residuals are in units of each observation's uncertainty (``observations.Observation.residual``: log space for
"of the order of"), the priors are the box of scipy's ``least_squares`` (trust-region reflective), and the fit is
done in the unit cube of the priors (u = (x - lo) / (hi - lo)) from the start point and a few Sobol points
(``scipy.stats.qmc``), keeping the best. A parameter set is *admissible* when chi^2 <= chi^2_level(n_obs).

- ``screen``: which parameters move any observation at all (the others are reported and left out);
- ``sensitivity``: the Jacobian at a point, as the change of each residual over each parameter's prior width;
- ``profile``: chi^2 minimized over the others at each grid value of one parameter (warm-started along the grid);
- ``subset_fit``: the best chi^2 of a subset of observations (single ones and pairs: what conflicts with what).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import chi2 as chi2_dist
from scipy.stats import qmc

from .model import ReconcileModel

__all__ = ["FitResult", "fit", "screen", "sensitivity", "profile", "subset_fit", "threshold"]


@dataclass(frozen=True)
class FitResult:
    x: np.ndarray                # parameter values
    residuals: np.ndarray        # every observation's residual at x
    chi2: float                  # over the fitted observations (all, unless a subset was asked)
    nfev: int


def threshold(level: float, dof: int) -> float:
    """chi^2 quantile at ``level`` for ``dof`` degrees of freedom."""
    return float(chi2_dist.ppf(level, max(int(dof), 1)))


def _to_x(m: ReconcileModel, u: np.ndarray, free: np.ndarray, x_fixed: np.ndarray) -> np.ndarray:
    lo, hi = m.bounds()
    x = x_fixed.copy()
    x[free] = lo[free] + np.clip(u, 0.0, 1.0) * (hi[free] - lo[free])
    return x


def fit(m: ReconcileModel, x0: np.ndarray | None = None, free: Sequence[int] | None = None,
        rows: Sequence[int] | None = None, starts: int = 0, max_nfev: int = 400, seed: int = 0) -> FitResult:
    """Least squares of the observations ``rows`` (default all) over the parameters ``free`` (default all), the
    rest held at ``x0`` (default the start values); ``starts`` extra Sobol starting points in the prior box."""
    n = len(m.fit)
    x_fixed = m.start() if x0 is None else np.asarray(x0, dtype=float).copy()
    fr = np.arange(n) if free is None else np.asarray(list(free), dtype=int)
    rw = slice(None) if rows is None else np.asarray(list(rows), dtype=int)
    lo, hi = m.bounds()
    if fr.size == 0:
        r = m.evaluate(x_fixed).residuals
        return FitResult(x_fixed, r, float(np.sum(r[rw] ** 2)), 1)

    def fun(u: np.ndarray) -> np.ndarray:
        return m.evaluate(_to_x(m, u, fr, x_fixed)).residuals[rw]

    u0s = [np.clip((x_fixed[fr] - lo[fr]) / (hi[fr] - lo[fr]), 0.0, 1.0)]
    if starts > 0:
        m2 = int(np.ceil(np.log2(starts)))
        u0s += list(qmc.Sobol(d=fr.size, scramble=True, seed=seed).random_base2(m2)[:starts])
    best, nfev = None, 0
    for u0 in u0s:
        sol = least_squares(fun, u0, bounds=(np.zeros(fr.size), np.ones(fr.size)), method="trf",
                            diff_step=1e-4, x_scale=1.0, max_nfev=max_nfev)
        nfev += int(sol.nfev)
        c = float(np.sum(sol.fun ** 2))
        if best is None or c < best[0]:
            best = (c, sol.x)
    assert best is not None
    x = _to_x(m, best[1], fr, x_fixed)
    r = m.evaluate(x).residuals
    return FitResult(x, r, float(np.sum(r[rw] ** 2)), nfev)


def sensitivity(m: ReconcileModel, x: np.ndarray, frac: float = 0.05) -> np.ndarray:
    """(n_obs, n_par): d (model value in units of the observation's uncertainty) / d parameter x prior width,
    central differences of ``frac`` of the width (one-sided at a bound): how many uncertainties an observation
    moves across a parameter's prior (``Observation.delta``: a range observation counts in its edge, as if
    outside it, so what moves it shows even while it sits inside)."""
    lo, hi = m.bounds()
    obs = m.obs.observations
    J = np.zeros((len(obs), len(m.fit)))
    for k in range(len(m.fit)):
        h = frac * (hi[k] - lo[k])
        up, dn = x.copy(), x.copy()
        up[k] = min(x[k] + h, hi[k])
        dn[k] = max(x[k] - h, lo[k])
        vu, vd = m.evaluate(up).values, m.evaluate(dn).values
        J[:, k] = [o.delta(vu[o.name], vd[o.name]) / ((up[k] - dn[k]) / (hi[k] - lo[k])) for o in obs]
    return J


def screen(m: ReconcileModel, tol: float = 1e-9) -> tuple[list[int], list[int]]:
    """(indices that move at least one observation, indices that move none) at the start point, judged by the
    model values themselves (not the residuals, which are flat inside an interval)."""
    x0 = m.start()
    lo, hi = m.bounds()
    base = m.evaluate(x0).values
    moving, idle = [], []
    for k in range(len(m.fit)):
        moved = False
        for target in (lo[k] + 0.25 * (hi[k] - lo[k]), lo[k] + 0.75 * (hi[k] - lo[k])):
            x = x0.copy()
            x[k] = target
            v = m.evaluate(x).values
            if any(abs(v[n] - base[n]) > tol * max(1.0, abs(base[n])) for n in base):
                moved = True
                break
        (moving if moved else idle).append(k)
    return moving, idle


def profile(m: ReconcileModel, best: FitResult, k: int, points: int, max_nfev: int) -> tuple[np.ndarray, np.ndarray]:
    """Profile chi^2 of parameter ``k`` on ``points`` values across its prior and at its best value: the others
    refitted at each, warm-started from the best fit outward in both directions."""
    lo, hi = m.bounds()
    grid = np.unique(np.r_[np.linspace(lo[k], hi[k], points), best.x[k]])    # the best value is a grid point
    points = grid.size
    prof = np.full(points, np.nan)
    others = [j for j in range(len(m.fit)) if j != k]
    i0 = int(np.argmin(np.abs(grid - best.x[k])))
    for direction in (range(i0, points), range(i0 - 1, -1, -1)):
        x = best.x.copy()
        for i in direction:
            x[k] = grid[i]
            r = fit(m, x, free=others, max_nfev=max_nfev)
            prof[i] = r.chi2
            x = r.x.copy()
    return grid, prof


def subset_fit(m: ReconcileModel, rows: Sequence[int], x0: np.ndarray, starts: int, max_nfev: int) -> FitResult:
    """The best fit of only the observations ``rows`` (all parameters free)."""
    return fit(m, x0, rows=rows, starts=starts, max_nfev=max_nfev)
