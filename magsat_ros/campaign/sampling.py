"""Member seeds and dispersion draws, derived deterministically from the campaign seed.

Member k's ``SeedSequence`` is child k of ``SeedSequence(campaign_seed)`` (what ``.spawn()`` hands out, built
directly from the spawn key so that member k does not depend on how many members the campaign has). It spawns
two grandchildren: [0] drives the dispersion draws (one ``numpy.random.Generator``, keys in sorted order,
one draw each), [1] gives the simulator seed of the member's sensor noise (63-bit integer). Rerunning member
k needs only the campaign seed, the spec and k.
"""
from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

from .errors import SpecError
from .spec import CampaignSpec, Dispersion, key_range

__all__ = ["MemberDraw", "member_seed_sequence", "member_draw", "draw_members", "draw_value"]


class MemberDraw(NamedTuple):
    member: int
    sim_seed: int                    # seed passed to simulate() for this member's sensor noise
    inputs: dict[str, float]         # dispersed key -> drawn value (in the key's unit)


def member_seed_sequence(campaign_seed: int, member: int) -> np.random.SeedSequence:
    """Child ``member`` of ``SeedSequence(campaign_seed)``; equal to ``SeedSequence(seed).spawn(member+1)[member]``."""
    root = np.random.SeedSequence(campaign_seed)
    return np.random.SeedSequence(root.entropy, spawn_key=root.spawn_key + (member,), pool_size=root.pool_size)


def draw_value(d: Dispersion, rng: np.random.Generator) -> float:
    """One draw of dispersion ``d`` (exactly one call on ``rng``)."""
    f = d.fields
    if d.dist == "normal":
        return float(rng.normal(f["mean"], f["sigma"]))
    if d.dist == "uniform":
        return float(rng.uniform(f["low"], f["high"]))
    if d.dist == "lognormal":
        return float(f["median"] * np.exp(f["sigma_ln"] * rng.standard_normal()))
    raise SpecError(f"dispersions.{d.key}.dist: {d.dist!r} is not a known distribution")


def member_draw(spec: CampaignSpec, member: int) -> MemberDraw:
    """Seed and drawn inputs of member ``member`` (0-based); range-checked against config/schema.yaml."""
    if not 0 <= member < spec.members:
        raise SpecError(f"member: {member!r} is out of range [0, {spec.members - 1}]")
    draws_ss, sim_ss = member_seed_sequence(spec.seed, member).spawn(2)
    rng = np.random.default_rng(draws_ss)
    inputs: dict[str, float] = {}
    for d in spec.dispersions:
        v = draw_value(d, rng)
        lo, hi = key_range(d.key)
        if not lo <= v <= hi:
            raise SpecError(f"dispersions.{d.key}: member {member} drew {v!r}, outside the valid range [{lo}, {hi}]; "
                            f"narrow the dispersion")
        inputs[d.key] = v
    sim_seed = int(sim_ss.generate_state(1, np.uint64)[0] >> np.uint64(1))
    return MemberDraw(member, sim_seed, inputs)


def draw_members(spec: CampaignSpec, members: Sequence[int] | None = None) -> list[MemberDraw]:
    """Draws of the given members (default: all)."""
    ids = range(spec.members) if members is None else members
    return [member_draw(spec, int(k)) for k in ids]
