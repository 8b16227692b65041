"""The nonlinear rival comparison and the prior rules on constructed flights with a known truth.

Each flight is made with one named effect (``generate_flight``); the diagnosis, blind to it, must name it as the
rule says. Truths: the effect and value the flight was made with; for the ambiguous case the collinearity of a
linear and a root-offset boom law at one boom length (docs/DIAGNOSIS.md section 5: both move the yaw bias torque
by a constant there); for the comparison rule itself a constructed table whose answer follows from the rule's text.
"""
from __future__ import annotations

import pytest

from magsat_ros.diagnosis.effects import load_effects, load_settings, nominal_params
from magsat_ros.diagnosis.flight import generate_flight
from magsat_ros.diagnosis.pipeline import DiagnosisConfig, diagnose
import numpy as np
from magsat_ros.diagnosis.selection import arc_robust_lr, choose, vuong_z

LIB = load_effects()


def _diagnose(truth, days, seed, effects, commands=None, **kw):
    fd, _ = generate_flight(truth, days, seed=seed, commands=commands)
    cfg = DiagnosisConfig.from_mapping(load_settings(), effects=effects, n_boot=50, max_fit_arcs=4, **kw)
    return diagnose(fd, nominal_params(), LIB, cfg)


def _row(name, pen, credible=True, significant=True, beyond=False, cost=None):
    return {"effect": name, "penalized_cost": pen, "credible": credible, "significant": significant,
            "beyond_prior": beyond, "cost": pen / 2.0 if cost is None else cost}


def test_choose_follows_the_rule():
    """Lowest penalized cost wins; a rival must be within the gap, credible, significant and within its prior."""
    t = [_row("a", 100.0), _row("b", 105.0, beyond=True), _row("c", 108.0)]
    best, rival = choose(t, 10.8)
    assert best["effect"] == "a" and rival["effect"] == "c"           # b is beyond its prior: not a rival
    best, rival = choose([_row("a", 100.0), _row("c", 112.0)], 10.8)
    assert rival is None                                              # outside the gap: the data prefer a
    best, rival = choose([_row("a", 90.0, credible=False), _row("c", 100.0)], 10.8)
    assert best["effect"] == "c" and rival is None                    # a fit on its widened bound drops out
    best, rival = choose([_row("a", 90.0, significant=False)], 10.8)
    assert best is None
    # c has two parameters more (penalty 2 ln n = 18 at n = 8,000) and fits exactly as well: only the penalty
    # prefers a, the data do not (likelihood ratio 0 < 10.8): a rival
    best, rival = choose([_row("a", 100.0, cost=50.0), _row("c", 118.0, cost=50.0)], 10.8)
    assert best["effect"] == "a" and rival["effect"] == "c"
    # ... and with a likelihood ratio of 12 in favour of a, it is not
    best, rival = choose([_row("a", 100.0, cost=50.0), _row("c", 118.0, cost=56.0)], 10.8)
    assert rival is None


def test_arc_robust_likelihood_ratio_leaves_out_the_arc_that_favours_the_best_most():
    best = [500.0, 420.0, 610.0, 480.0]
    other = [505.0, 440.0, 611.0, 530.0]                               # d = 10, 40, 2, 100
    assert arc_robust_lr(best, other) == pytest.approx(52.0)
    assert arc_robust_lr(best[:1], other[:1]) == np.inf               # one arc: nothing to replicate it
    assert arc_robust_lr(best, other[:3]) == np.inf                   # not the same arcs


def test_a_likelihood_ratio_carried_by_one_arc_leaves_a_rival():
    """Both fit alike on every arc but one; that arc alone gives a likelihood ratio of 40 (> the gap of 10.8)."""
    a = {**_row("a", 100.0, cost=4000.0), "arc_costs": [500.0] * 8}
    c = {**_row("c", 140.0, cost=4020.0), "arc_costs": [500.0] * 7 + [520.0]}
    assert choose([a, c], 10.8)[1] is None                            # without the arc rule: the data prefer a
    assert choose([a, c], 10.8, by_arc=True)[1]["effect"] == "c"
    # the same ratio of 40 spread over the arcs (5 each): 35 without the best arc, no rival
    c2 = {**c, "arc_costs": [502.5] * 8}
    assert choose([a, c2], 10.8, by_arc=True)[1] is None
    # every arc prefers a, by very different amounts (80-1420): replicated, no rival
    a4 = {**a, "arc_costs": [300.0] * 4}
    c4 = {**c, "arc_costs": [340.0, 517.0, 377.5, 1010.0]}
    assert choose([a4, c4], 10.8, by_arc=True)[1] is None



def test_vuong_statistic_is_standard_normal_when_two_fits_are_alike_and_grows_as_their_gap_does():
    """Truth: Vuong (1989). Two fits whose whitened residuals are independent N(0, 1) samples fit alike: z is
    standard normal (fraction of |z| > 1.96 within the binomial 99.9% band of 5% over 2,000 replicates). A fit
    whose residuals are the other's shifted by delta: d_i = 2 delta r_i + delta^2, so z ~ N(sqrt(n) delta / 2, 1)
    (closed form; the mean of 400 replicates within 4 of its standard errors)."""
    rng = np.random.default_rng(5)
    n, reps = 4000, 2000
    z = np.array([vuong_z(rng.standard_normal(n), rng.standard_normal(n)) for _ in range(reps)])
    frac = float(np.mean(np.abs(z) > 1.96))
    half = 3.29 * np.sqrt(0.05 * 0.95 / reps)
    assert abs(frac - 0.05) < half, frac
    delta = 0.1
    zs = [vuong_z(r, r + delta) for r in (rng.standard_normal(n) for _ in range(400))]
    assert abs(np.mean(zs) - np.sqrt(n) * delta / 2.0) < 4.0 / np.sqrt(400)
    r = rng.standard_normal(n)
    assert vuong_z(r, r) == 0.0 and vuong_z(r, r[:-1]) == np.inf and vuong_z(None, r) == np.inf


def test_a_likelihood_ratio_within_its_own_spread_leaves_a_rival():
    """A likelihood ratio of 31 (> the gap of 10.8, spread over every arc alike) that is d_i = 2 delta r_i +
    delta^2 over 6,800 residuals: z = 31 / sqrt(6800 var d) ~ sqrt(31) / 2 = 2.8 < sqrt(10.8) = 3.29 (p = 0.001):
    not significant against its own spread, a rival. The same residual shift at 100x the likelihood ratio: none."""
    rng = np.random.default_rng(7)
    n = 6800
    r = rng.standard_normal(n)
    delta = np.sqrt(31.0 / n)
    ro = r + delta
    ro *= np.sqrt((np.sum(r ** 2) + 31.0) / np.sum(ro ** 2))        # exactly 31 more than the best's sum of squares
    a = {**_row("a", 2 * 0.5 * float(r @ r), cost=0.5 * float(r @ r)), "_r": r}
    c = {**_row("c", 2 * 0.5 * float(ro @ ro), cost=0.5 * float(ro @ ro)), "_r": ro}
    assert 2 * (c["cost"] - a["cost"]) == pytest.approx(31.0)
    assert choose([a, {k: v for k, v in c.items() if k != "_r"}], 10.8)[1] is None   # by the likelihood ratio alone
    assert vuong_z(r, ro) < np.sqrt(10.8)
    assert choose([a, c], 10.8)[1]["effect"] == "c"
    ro10 = r + 10.0 * delta
    c10 = {**_row("c", float(ro10 @ ro10), cost=0.5 * float(ro10 @ ro10)), "_r": ro10}
    assert vuong_z(r, ro10) > 10.0 and choose([a, c10], 10.8)[1] is None


def test_strong_effect_whose_linear_signature_misleads():
    """A 2.5 m boom root offset: the linear screening ranks another effect first; the nonlinear comparison names
    the root offset, at its value."""
    rep = _diagnose({"aero_boom_root_offset_m": 2.5}, 0.7, 12,
                    ("panel_aero", "aero_boom_root_offset", "com_offset", "nrlmsis"))
    assert rep.which["ranking"][0]["effect"] != "aero_boom_root_offset"
    assert rep.verdict.verdict == "effect aero_boom_root_offset"
    assert abs(rep.which["fit"]["aero_boom_root_offset"]["value"][0] - 2.5) < 0.15


def test_effect_beyond_its_prior_is_reported_as_such():
    """Super-rotation scale 2.8 (prior 0..2): fitted beyond the prior, named with its value and prior."""
    rep = _diagnose({"atmosphere_superrotation_scale": 2.8}, 0.7, 13,
                    ("superrotation", "density_scale", "panel_aero", "com_offset"))
    v = rep.verdict
    assert v.verdict == "effect superrotation, beyond its prior"
    b = v.beyond_prior["superrotation"]["atmosphere_superrotation_scale"]
    assert b["prior"] == [0.0, 2.0] and abs(b["value"] - 2.8) < 0.15


def test_rival_outside_its_prior_is_no_rival():
    """Flown at 4.7 m with a 1.5 m root offset: a com_offset along the boom fits the same constant yaw torque as
    well (cost within 1), but only at ~0.1 m, three times its prior's edge: it is not a rival. The flight holds
    one boom length, so the root offset is not named apart from the other boom law (``separated_by``): the verdict
    is the two boom laws, the root offset first, with the boom steps that would separate them."""
    rep = _diagnose({"aero_boom_root_offset_m": 1.5}, 0.7, 14,
                    ("aero_boom_root_offset", "aero_boom_linear", "com_offset"),
                    commands=[(0.0, "boom_length_m", 4.7), (0.0, "rollyaw_error_bound_deg", 10.0)])
    assert rep.verdict.verdict == "ambiguous between aero_boom_root_offset and aero_boom_linear"
    assert "boom-length steps" in rep.verdict.separate_with and "one boom length" in rep.verdict.detail
    c = {r["effect"]: r for r in rep.which["nonlinear_selection"]["candidates"]}
    assert c["com_offset"]["beyond_prior"] and abs(c["com_offset"]["value"][1]) > 0.03
    assert abs(c["com_offset"]["cost"] - c["aero_boom_root_offset"]["cost"]) < 5.0
    assert abs(rep.which["fit"]["aero_boom_root_offset"]["value"][0] - 1.5) < 0.05


def test_ambiguous_pair():
    """Without the IR / gyro telemetry an IR pitch bias b and a gyro bias b wn / (2 zeta) give the same true pitch
    (superposition in the linear pitch loop, test_pipeline.py): "ambiguous between" the two, each credible.
    (A Coulomb wheel friction does the same, docs/DIAGNOSIS.md 6b; it is left out so that the pair is determined.)"""
    import dataclasses
    import numpy as np
    fd, _ = generate_flight({"ir_pitch_bias_deg": 0.075}, 0.7, seed=16)
    fd = dataclasses.replace(fd, ir_t_s=np.zeros(0), ir_roll_pitch_rad=np.zeros((0, 2)), gyro_t_s=np.zeros(0),
                             gyro_rate_rad_s=np.zeros(0))
    cfg = DiagnosisConfig.from_mapping(load_settings(), effects=("gyro_bias", "ir_pitch_bias"),
                                       n_boot=50, max_fit_arcs=4)
    rep = diagnose(fd, nominal_params(), LIB, cfg)
    v = rep.verdict
    assert v.kind == "ambiguous" and set(v.effects) == {"ir_pitch_bias", "gyro_bias"}
    for n in ("gyro_bias", "ir_pitch_bias"):
        f = rep.which["fit"][n]
        (lo, hi), = f["prior"]
        assert lo <= f["value"][0] <= hi
    assert abs(rep.which["fit"]["ir_pitch_bias"]["value"][0] - 0.075) < 0.01
