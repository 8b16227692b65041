"""The effect library: candidate unmodelled effects, read from ``config/effects.yaml``.

Each effect is either a set of continuous parameter keys of ``config/magsat.yaml`` (``kind: parameter``: a nominal
value, a physical prior range and a finite-difference step per key) or a discrete model-law switch
(``kind: model_form``: its fitted parameter is the amplitude ``a`` of the difference, 1 = the full switch).
Every key and switch is checked against ``config/schema.yaml`` on loading, so a typo names itself.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from ..core.errors import ParameterError
from ..core.params import Params, config_dir, load_params, validate_value
from ..core.yamlfile import read_yaml

__all__ = ["Effect", "ParamKey", "load_effects", "nominal_params", "effects_config_path",
           "nominal_config_path", "load_settings", "apply_effects", "parse_effects_arg", "MODEL_FORM_PRIOR"]

#: prior range of the amplitude of a model-form switch (1 = the full switch; 0 = nominal)
MODEL_FORM_PRIOR = (0.0, 1.5)


@dataclass(frozen=True)
class ParamKey:
    """One continuous key of an effect: its nominal value, physical prior [lo, hi] and difference step."""

    key: str
    nominal: float
    prior: tuple[float, float]
    step: float


@dataclass(frozen=True)
class Effect:
    """A named candidate effect of the library."""

    name: str
    title: str
    kind: str                                   # "parameter" | "model_form"
    keys: tuple[ParamKey, ...] = ()
    switch: Mapping[str, Any] = field(default_factory=dict)
    source: str = ""
    separate_with: str = ""
    report: str = ""
    batch_override: Mapping[str, float] = field(default_factory=dict)
    separated_by: str = ""                      # a manoeuvre (SEPARATED_BY) without which the flight cannot tell
                                                # this effect from the other effects with the same tag

    @property
    def n_params(self) -> int:
        return len(self.keys) if self.kind == "parameter" else 1

    @property
    def param_names(self) -> list[str]:
        return [k.key for k in self.keys] if self.kind == "parameter" else [f"{self.name}_amplitude"]

    @property
    def priors(self) -> list[tuple[float, float]]:
        return [k.prior for k in self.keys] if self.kind == "parameter" else [MODEL_FORM_PRIOR]

    def overrides(self, values: "list[float] | tuple[float, ...]") -> dict[str, Any]:
        """Parameter overrides that switch this effect on at ``values`` (one per param_names entry).

        A model-form effect has only the full switch (any amplitude > 0.5 turns it on), because the core's model
        laws are discrete; its amplitude exists only in the linearized fit.
        """
        if self.kind == "parameter":
            return {k.key: float(v) for k, v in zip(self.keys, values)}
        return dict(self.switch) if float(values[0]) > 0.5 else {}


def effects_config_path() -> Path:
    return config_dir() / "effects.yaml"


def nominal_config_path() -> Path:
    return config_dir() / "nominal_model.yaml"


def nominal_params(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> Params:
    """The nominal ("prelaunch") model: config/nominal_model.yaml over magsat.yaml (or ``path``)."""
    return load_params(path if path is not None else nominal_config_path(), overrides)


def load_settings(path: str | Path | None = None) -> dict[str, Any]:
    """The diagnoser's own settings (``diagnosis:`` block of config/effects.yaml)."""
    p = Path(path) if path is not None else effects_config_path()
    with open(p, encoding="utf-8") as f:
        doc = yaml.safe_load(f)
    return dict(doc.get("diagnosis") or {})


#: the manoeuvres an effect's ``separated_by`` may name: boom_steps = boom-length steps (the flight's boom length
#: must span at least the diagnosis setting ``one_boom_length_span_m``)
SEPARATED_BY = ("boom_steps",)


def _separated_by(spec: Mapping[str, Any], where: str) -> str:
    v = str(spec.get("separated_by", "") or "")
    if v and v not in SEPARATED_BY:
        raise ParameterError(f"{where}: separated_by must be one of {', '.join(SEPARATED_BY)}, got {v!r}")
    return v


def load_effects(path: str | Path | None = None) -> dict[str, Effect]:
    """Read and validate the effect library; returns {name: Effect} in file order."""
    p = Path(path) if path is not None else effects_config_path()
    doc = read_yaml(p, ParameterError, "effect library file")
    if not isinstance(doc, dict) or not isinstance(doc.get("effects"), dict):
        raise ParameterError(f"{p}: expected a mapping 'effects: {{name: ...}}'")
    out: dict[str, Effect] = {}
    for name, spec in doc["effects"].items():
        kind = spec.get("kind")
        where = f"{p}: effect {name!r}"
        if kind == "parameter":
            keys = []
            for key, ks in (spec.get("keys") or {}).items():
                try:
                    lo, hi = (float(x) for x in ks["prior"])
                    nominal = float(ks["nominal"])
                    step = float(ks["step"])
                except (KeyError, TypeError, ValueError):
                    raise ParameterError(f"{where}: key {key!r} needs nominal, prior [lo, hi] and step") from None
                for v in (lo, hi, nominal):
                    validate_value(key, v)
                if not lo <= nominal <= hi or step <= 0.0 or not lo < hi:
                    raise ParameterError(f"{where}: key {key!r} needs lo <= nominal <= hi, lo < hi and step > 0")
                keys.append(ParamKey(key, nominal, (lo, hi), step))
            if not keys:
                raise ParameterError(f"{where}: a parameter effect needs at least one key")
            eff = Effect(name, str(spec.get("title", name)), kind, tuple(keys), {}, str(spec.get("source", "")),
                         str(spec.get("separate_with", "")), str(spec.get("report", "")),
                         separated_by=_separated_by(spec, where))
        elif kind == "model_form":
            switch = dict(spec.get("switch") or {})
            if not switch:
                raise ParameterError(f"{where}: a model_form effect needs a 'switch' mapping")
            for key, v in switch.items():
                validate_value(key, v)
            eff = Effect(name, str(spec.get("title", name)), kind, (), switch, str(spec.get("source", "")),
                         str(spec.get("separate_with", "")), str(spec.get("report", "")),
                         {str(k): float(v) for k, v in (spec.get("batch_override") or {}).items()},
                         separated_by=_separated_by(spec, where))
        else:
            raise ParameterError(f"{where}: kind must be 'parameter' or 'model_form', got {kind!r}")
        out[name] = eff
    return out


def parse_effects_arg(text: str | None, library: Mapping[str, Effect]) -> dict[str, Any]:
    """Parse ``NAME=VALUE,...`` into parameter overrides.

    NAME is a library effect (its single key, or the amplitude/switch of a model-form effect: ``igrf=1``) or any
    key of config/magsat.yaml (``inertia_Iyz_kg_m2=1.0``), which is how out-of-library effects are injected.
    """
    out: dict[str, Any] = {}
    if not text:
        return out
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        if "=" not in item:
            raise ParameterError(f"--effects: {item!r} is not NAME=VALUE (effects: {', '.join(library)})")
        name, raw = (s.strip() for s in item.split("=", 1))
        value: Any = _parse_scalar(raw)
        if name in library:
            eff = library[name]
            if eff.kind == "model_form":
                out.update(eff.overrides([float(value)]))
                continue
            if len(eff.keys) != 1:
                raise ParameterError(f"--effects: {name!r} has several keys ({', '.join(eff.param_names)}); "
                                     "name the key itself, e.g. " + f"{eff.keys[0].key}=0.01")
            name = eff.keys[0].key
        out[name] = validate_value(name, value)
    return out


def apply_effects(base: Params, overrides: Mapping[str, Any]) -> Params:
    return base.replace(**dict(overrides)) if overrides else base


def _parse_scalar(raw: str) -> Any:
    low = raw.lower()
    if low in ("true", "on", "yes"):
        return True
    if low in ("false", "off", "no"):
        return False
    try:
        return int(raw) if raw.lstrip("+-").isdigit() else float(raw)
    except ValueError:
        return raw
