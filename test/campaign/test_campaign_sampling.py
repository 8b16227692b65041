"""Member seeds and draws: numpy's SeedSequence.spawn is the truth; draw statistics against closed forms."""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from magsat_ros.campaign import draw_members, member_draw, member_seed_sequence, spec_from_dict

SPEC = {"campaign": {
    "seed": 20261215, "members": 2000, "batch_size": 100, "days": 0.01, "record_every": 60,
    "dispersions": {
        "inertia_Ixx_kg_m2": {"dist": "normal", "mean": 20.0, "sigma": 1.0},
        "atmosphere_density_scale": {"dist": "lognormal", "median": 1.0, "sigma_ln": 0.3},
        "atmosphere_superrotation_scale": {"dist": "uniform", "low": 0.5, "high": 1.5},
    }}}
# sampling tolerance: 5 standard errors (two-sided false-alarm probability ~6e-7 per check)
N_SE = 5.0


def test_member_seed_sequence_is_numpy_spawn_child() -> None:
    children = np.random.SeedSequence(SPEC["campaign"]["seed"]).spawn(7)
    for k, child in enumerate(children):
        mine = member_seed_sequence(SPEC["campaign"]["seed"], k)
        assert np.array_equal(mine.generate_state(8), child.generate_state(8))


def test_a_member_draw_does_not_depend_on_the_campaign_size_or_order() -> None:
    spec = spec_from_dict(SPEC)
    small = dataclasses.replace(spec, members=5)
    assert member_draw(spec, 3) == member_draw(small, 3)
    assert draw_members(spec, [4, 1])[1] == member_draw(spec, 1)
    seeds = [d.sim_seed for d in draw_members(spec)]
    assert len(set(seeds)) == len(seeds)                          # every member its own noise seed
    assert all(0 <= s < 2**63 for s in seeds)
    other = spec_from_dict({"campaign": {**SPEC["campaign"], "seed": 1}})
    assert member_draw(other, 3).inputs != member_draw(spec, 3).inputs


def test_draw_statistics_match_the_distributions() -> None:
    spec = spec_from_dict(SPEC)
    draws = draw_members(spec)
    n = len(draws)
    ixx = np.array([d.inputs["inertia_Ixx_kg_m2"] for d in draws])
    rho = np.array([d.inputs["atmosphere_density_scale"] for d in draws])
    lam = np.array([d.inputs["atmosphere_superrotation_scale"] for d in draws])
    # normal(20, 1): mean standard error sigma/sqrt(n); variance standard error sigma^2 sqrt(2/(n-1))
    assert abs(ixx.mean() - 20.0) < N_SE / math.sqrt(n)
    assert abs(ixx.var(ddof=1) - 1.0) < N_SE * math.sqrt(2.0 / (n - 1))
    # lognormal(median 1, sigma_ln 0.3): log is normal(0, 0.3)
    assert abs(np.log(rho).mean()) < N_SE * 0.3 / math.sqrt(n)
    assert abs(np.log(rho).std(ddof=1) - 0.3) < N_SE * 0.3 * math.sqrt(1.0 / (2 * (n - 1)))
    # uniform(0.5, 1.5): inside the bounds, mean 1, variance 1/12
    assert lam.min() >= 0.5 and lam.max() < 1.5
    assert abs(lam.mean() - 1.0) < N_SE * math.sqrt(1.0 / 12.0 / n)
    # the keys are drawn independently: sample correlation within 5 standard errors (1/sqrt(n)) of 0
    assert abs(np.corrcoef(ixx, lam)[0, 1]) < N_SE / math.sqrt(n)
