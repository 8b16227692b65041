"""Campaign spec: a YAML file naming the members, the seed and the dispersion of each batchable key.

Layout (every key required unless marked optional)::

    campaign:
      name: default                  # optional; names the output files
      seed: 20260101                 # campaign seed, integer >= 0 (numpy SeedSequence entropy)
      members: 32                    # number of Monte Carlo members
      batch_size: 8                  # members per simulate() call (one Dask task per batch)
      days: 1.0                      # simulated days per member
      record_every: 60               # keep every N-th control step in the time series
      params_file: scenario.yaml     # optional; relative to the spec file; default config/magsat.yaml
      overrides: {aero_model: panel} # optional; fixed config overrides for every member
      dispersions:
        inertia_Ixx_kg_m2: {dist: normal, mean: 20.0, sigma: 0.5}   # mean optional (default: nominal)
        atmosphere_density_scale: {dist: lognormal, sigma_ln: 0.3}  # median optional (default: nominal)
        atmosphere_superrotation_scale: {dist: uniform, low: 0.8, high: 1.2}

A dispersed key is a number of config/schema.yaml or one of simulate()'s non-config member
overrides (schema.yaml ``campaign_member_overrides``). Whether the simulator really uses it per member is
checked by :func:`magsat_ros.campaign.verify.verify_dispersions` before any member runs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from ..core.params import Params, load_params
from ..core.schema import check_number, load_schema, member_override_ranges
from .errors import SpecError

__all__ = ["Dispersion", "CampaignSpec", "load_spec", "spec_from_dict", "DISTRIBUTIONS", "key_range", "nominal_value"]

# distribution -> (required fields, optional fields)
DISTRIBUTIONS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "normal": (("sigma",), ("mean",)),
    "uniform": (("low", "high"), ()),
    "lognormal": (("sigma_ln",), ("median",)),
}
_TOP_REQUIRED = ("seed", "members", "batch_size", "days", "record_every", "dispersions")
_TOP_OPTIONAL = ("name", "params_file", "overrides")
_MAX_MEMBERS = 1_000_000
_MAX_DAYS = 400.0          # simulate()'s own limit


@dataclass(frozen=True)
class Dispersion:
    """One dispersed key: ``dist`` in DISTRIBUTIONS with its fields (in the key's own unit)."""

    key: str
    dist: str
    fields: Mapping[str, float]

    def as_dict(self) -> dict[str, Any]:
        return {"dist": self.dist, **dict(self.fields)}


@dataclass(frozen=True)
class CampaignSpec:
    name: str
    seed: int
    members: int
    batch_size: int
    days: float
    record_every: int
    dispersions: tuple[Dispersion, ...]        # sorted by key: the order of the draws
    overrides: Mapping[str, Any] = field(default_factory=dict)
    params_file: str | None = None            # as written in the spec (relative to base_dir)
    base_dir: str = "."

    @property
    def keys(self) -> list[str]:
        return [d.key for d in self.dispersions]

    def params(self) -> Params:
        """The nominal Params of every member (params_file + overrides), validated."""
        path = None if self.params_file is None else str(Path(self.base_dir) / self.params_file)
        return load_params(path, overrides=dict(self.overrides))

    def as_dict(self) -> dict[str, Any]:
        """The spec in its YAML form (for the results file's metadata and for Dask tasks)."""
        d: dict[str, Any] = {"name": self.name, "seed": self.seed, "members": self.members,
                             "batch_size": self.batch_size, "days": self.days, "record_every": self.record_every,
                             "overrides": dict(self.overrides),
                             "dispersions": {x.key: x.as_dict() for x in self.dispersions}}
        if self.params_file is not None:
            d["params_file"] = self.params_file
        return d


def key_range(key: str) -> tuple[float, float]:
    """Valid range of a dispersible key; SpecError (listing what is dispersible) for anything else."""
    spec = load_schema().get(key)
    if spec is not None and spec.type == "number" and spec.range is not None:
        return float(spec.range[0]), float(spec.range[1])
    special = member_override_ranges()
    if key in special:
        return special[key]
    if spec is not None:
        raise SpecError(f"dispersions.{key}: not a dispersible number (its type in config/schema.yaml is "
                        f"{spec.type}); dispersible keys are the schema's numbers and {sorted(special)}")
    raise SpecError(f"dispersions.{key}: unknown key (not a number of config/schema.yaml nor {sorted(special)})")


def nominal_value(params: Params, key: str) -> float:
    """The value a member gets when ``key`` is not dispersed (config value, or simulate()'s default)."""
    if key in set(params):
        return float(params[key])
    if key == "boom_length_cmd_m":
        return float(params["trim_boom_length_initial_m"])
    if key == "wheel_speed_initial_rpm":
        return float(params["wheel_speed_nominal_rpm"])
    if key == "srp_scale":
        return 1.0 if params["srp_enabled"] else 0.0
    raise SpecError(f"dispersions.{key}: not a parameter simulate() knows")


def _number(where: str, v: Any, lo: float = -math.inf, hi: float = math.inf, integer: bool = False,
            open_lo: bool = False) -> Any:
    return check_number(where, v, lo, hi, integer=integer, open_lo=open_lo, error=SpecError)


def _dispersion(key: str, d: Any, nominal: Params) -> Dispersion:
    lo, hi = key_range(key)
    where = f"dispersions.{key}"
    if not isinstance(d, Mapping) or "dist" not in d:
        raise SpecError(f"{where}: expected a mapping with 'dist' (one of {sorted(DISTRIBUTIONS)}), got {d!r}")
    dist = d["dist"]
    if dist not in DISTRIBUTIONS:
        raise SpecError(f"{where}.dist: {dist!r} is not one of {sorted(DISTRIBUTIONS)}")
    req, opt = DISTRIBUTIONS[dist]
    extra = sorted(set(d) - {"dist", *req, *opt})
    if extra:
        raise SpecError(f"{where}: unknown field {extra[0]!r} for dist {dist} (valid: {list(req + opt)})")
    for r in req:
        if r not in d:
            raise SpecError(f"{where}: dist {dist} needs {r!r} (fields: {list(req + opt)})")
    f: dict[str, float] = {}
    nom = nominal_value(nominal, key)
    if dist == "normal":
        f["mean"] = _number(f"{where}.mean", d.get("mean", nom), lo, hi)
        f["sigma"] = _number(f"{where}.sigma", d["sigma"], 0.0, hi - lo, open_lo=True)
    elif dist == "uniform":
        f["low"] = _number(f"{where}.low", d["low"], lo, hi)
        f["high"] = _number(f"{where}.high", d["high"], lo, hi)
        if not f["low"] < f["high"]:
            raise SpecError(f"{where}: low ({f['low']}) must be < high ({f['high']})")
    else:
        f["median"] = _number(f"{where}.median", d.get("median", nom), max(lo, 0.0), hi, open_lo=True)
        f["sigma_ln"] = _number(f"{where}.sigma_ln", d["sigma_ln"], 0.0, 5.0, open_lo=True)
    return Dispersion(key, dist, f)


def spec_from_dict(doc: Any, base_dir: str = ".") -> CampaignSpec:
    """Validate a spec mapping (the YAML's ``campaign:`` block or the block itself)."""
    if isinstance(doc, Mapping) and set(doc) == {"campaign"}:
        doc = doc["campaign"]
    if not isinstance(doc, Mapping):
        raise SpecError(f"campaign spec: expected a mapping ('campaign: {{seed: ..., dispersions: ...}}'), got {doc!r}")
    unknown = sorted(set(doc) - set(_TOP_REQUIRED) - set(_TOP_OPTIONAL))
    if unknown:
        raise SpecError(f"campaign.{unknown[0]}: unknown key (valid: {list(_TOP_REQUIRED + _TOP_OPTIONAL)})")
    for k in _TOP_REQUIRED:
        if k not in doc:
            raise SpecError(f"campaign.{k}: missing (required: {list(_TOP_REQUIRED)})")
    seed = _number("campaign.seed", doc["seed"], 0, 2**63 - 1, integer=True)
    members = _number("campaign.members", doc["members"], 1, _MAX_MEMBERS, integer=True)
    batch = _number("campaign.batch_size", doc["batch_size"], 1, _MAX_MEMBERS, integer=True)
    days = _number("campaign.days", doc["days"], 0.0, _MAX_DAYS, open_lo=True)
    rec = _number("campaign.record_every", doc["record_every"], 1, 10**7, integer=True)
    name = doc.get("name", "campaign")
    if not isinstance(name, str) or not name or not all(c.isalnum() or c in "-_." for c in name):
        raise SpecError(f"campaign.name: expected a non-empty file-name-safe string (letters, digits, -_.), got {name!r}")
    overrides = doc.get("overrides") or {}
    if not isinstance(overrides, Mapping):
        raise SpecError(f"campaign.overrides: expected a mapping of config keys, got {overrides!r}")
    pf = doc.get("params_file")
    if pf is not None and not isinstance(pf, str):
        raise SpecError(f"campaign.params_file: expected a path string, got {pf!r}")
    disp = doc["dispersions"]
    if not isinstance(disp, Mapping) or not disp:
        raise SpecError("campaign.dispersions: expected a non-empty mapping {key: {dist: ..., ...}}")
    spec = CampaignSpec(name=name, seed=seed, members=members, batch_size=batch, days=days, record_every=rec,
                        dispersions=(), overrides=dict(overrides), params_file=pf, base_dir=base_dir)
    try:
        nominal = spec.params()
    except Exception as exc:  # ParameterError from load_params: say it comes from the spec
        raise SpecError(f"campaign.overrides/params_file: {exc}") from None
    for key in disp:
        if not isinstance(key, str):
            raise SpecError(f"campaign.dispersions: keys must be parameter names, got {key!r}")
        if key in overrides:
            raise SpecError(f"dispersions.{key}: also fixed in campaign.overrides; keep one")
    ds = tuple(_dispersion(k, disp[k], nominal) for k in sorted(disp))
    return CampaignSpec(name=name, seed=seed, members=members, batch_size=batch, days=days, record_every=rec,
                        dispersions=ds, overrides=dict(overrides), params_file=pf, base_dir=base_dir)


def load_spec(path: str | Path) -> CampaignSpec:
    """Read and validate a campaign spec YAML; SpecError (one line, naming the key) if it is bad."""
    p = Path(path)
    try:
        doc = yaml.safe_load(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SpecError(f"{path}: no such campaign spec") from None
    except yaml.YAMLError as exc:
        raise SpecError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    return spec_from_dict(doc, base_dir=str(p.parent))
