"""The verdict logic on synthetic signatures whose answer is known by construction."""
from __future__ import annotations

import numpy as np

from magsat_ros.diagnosis.attribution import Settings, canonical_correlation, select_effects, structure_tests, verdict
from magsat_ros.diagnosis.effects import load_effects
from magsat_ros.diagnosis.linear import Arc, build_system

LIB = load_effects()


def _system(rng, amp, K=10, n=140, collinear=False, extra=0.0):
    arcs = []
    for _ in range(K):
        t = np.arange(n) * 60.0
        u = np.mod(2 * np.pi * t / 5540.0 + rng.uniform(0, 6.3), 2 * np.pi)
        s1 = np.cos(u)
        s2 = np.cos(u + 0.02) if collinear else np.sin(2 * u)
        s3 = t / t[-1]
        struct = np.stack([np.sin(3 * u), np.cos(3 * u)], axis=1)
        r = amp * s1 + extra * np.sin(3 * u) + rng.normal(size=n)
        cols = np.concatenate([np.stack([s1, s2, s3], axis=1), struct], axis=1)[:, None, :]
        arcs.append(Arc(t, u, u, r[:, None], np.ones((n, 1, 1)), cols, np.ones(n, dtype=bool)))
    return build_system(arcs, None, ["superrotation", "inertia_Ixz", "density_scale", "s1", "s2"])


GROUPS = {"superrotation": [0], "inertia_Ixz": [1], "density_scale": [2]}
STRUCT = {"ch 3/rev": [3, 4]}


def _run(s, settings=Settings()):
    att = select_effects(s, GROUPS, LIB, {}, settings)
    base = [i for n in att.selected for i in GROUPS[n]]
    rem = structure_tests(s, STRUCT, base, settings.alpha)
    tot = s.fit([0, 1, 2, 3, 4]).ss_explained
    left = s.fit([3, 4], base).ss_explained
    share = 1 - left / tot if att.selected else 0.0
    return verdict(att, rem, share, LIB, settings)


def test_null_is_no_significant_gap():
    assert _run(_system(np.random.default_rng(6), 0.0))["kind"] == "none"


def test_strong_single_effect_is_named():
    v = _run(_system(np.random.default_rng(7), 0.5))
    assert v["verdict"] == "effect superrotation"


def test_collinear_signatures_are_ambiguous_and_say_what_separates_them():
    s = _system(np.random.default_rng(8), 0.5, collinear=True)
    assert canonical_correlation(s, [0], [1]) > 0.99
    v = _run(s)
    assert v["kind"] == "ambiguous" and set(v["effects"]) == {"superrotation", "inertia_Ixz"}
    assert v["separate_with"]


def test_structure_outside_the_library_is_not_explained():
    v = _run(_system(np.random.default_rng(9), 0.0, extra=0.5))
    assert v["kind"] == "not_explained" and v["where"] == ["ch 3/rev"]
