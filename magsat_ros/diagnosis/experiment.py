"""The experiment that separates two rival explanations (``magsat diagnose BAG --propose-experiment``).

When the verdict is "ambiguous between X and Y", both hypotheses fit the flight so far, each at its own fitted
value. A new flight under a different ground-command sequence can tell them apart if the two hypotheses respond
to it differently by more than the noise and more than either one can absorb by refitting its own parameter.

Design. The new flight's training span is cut into the diagnoser's own arcs (``arc_orbits`` orbits on the
``bin_s`` grid, starting at the new flight's t = 0) and into ``segments`` groups of whole arcs; a candidate plan
changes ground settings only at segment starts (boom steps and staircases, pitch-bias steps, coils off for one
segment, a tighter roll-yaw bound, a narrower dump band; config/experiment.yaml), every command range-checked
like the flight logic checks it. Each arc is one batched simulator call holding, for every candidate plan, the
members: X and Y at their fitted values, one finite-difference member per parameter of each, and the five
initial-state nuisance members, all restarted from the plan's X trajectory at the arc start (as the diagnoser
restarts every arc from the flight's own state) with the plan's commands per member (``simulate(...,
member_commands=)``). The predicted separation of a plan, for truth X and model Y, is

    d(X -> Y) = || P_perp [N_k, J_Y] W (c_X - c_Y) ||    (noise units, summed over the counted arcs)

with c the binned fit channels divided by the diagnoser's channel scales, W the AR prewhitening the diagnoser
fits on the old flight's residual (``linear.fit_noise_models``), N_k the per-arc nuisance columns (projected out
per arc) and J_Y the signature of Y's own parameters (shared by all arcs): what is left after Y refits. d^2 is the
expected likelihood-ratio gap 2 (cost_Y - cost_X) the diagnoser would see on the new data; the verdict stops
being "ambiguous" above ``ambiguity_lr`` (d above its square root). A plan is scored by the smaller of d(X -> Y)
and d(Y -> X) (the truth is not known). Arcs where X and Y make different coil decisions are not counted (such
a difference is real but fragile: noise moves the firing times).

Realized separation (``realized_separation``): on the new flight's data, both hypotheses are simulated on the
diagnoser's training arcs, each refitted linearly in its own parameters with the nuisance per arc, and the
whitened costs compared: sign(LR) sqrt(|LR|), LR = cost_Y - cost_X in the same noise metric (AR models fitted on
the new flight's residual at the better hypothesis, after the per-arc nuisance fit).

Admissible plans only: a plan must not make the spacecraft fire its coils where holding every setting does not
(coil decisions cannot be predicted to the bin under noise: an arc whose firings differ diverges for any model),
and the predicted roll and yaw of both hypotheses must stay within ``excursion_max_deg``, or within what holding every
setting gives where that is larger (a flight whose own roll exceeds the limit would otherwise have no admissible
plan at all, the hold included).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..core.errors import CommandError, MagsatError
from ..core.params import Params, config_dir, validate_value
from .baseline import COMMAND_KEYS, NUISANCE_KEYS, arc_params, baseline_params, orbit_period_s, perturbed_state, \
    sim_channels
from .channels import CHANNELS
from .effects import Effect
from .flightdata import FlightData
from .result import DiagnosisReport

__all__ = ["Hypothesis", "Plan", "load_experiment_settings", "hypotheses_from_report", "final_settings",
           "candidate_plans", "design_experiment", "design_for_report", "format_script", "script_commands", "read_script_header",
           "realized_separation"]

CH = {c: i for i, c in enumerate(CHANNELS)}
#: core command name -> console word (core/ground_commands.py WORDS, inverted)
_CONSOLE_WORD = {"boom_length_m": "boom", "pitch_bias_deg": "pitch_bias", "rollyaw_error_bound_deg": "rollyaw_bound",
                 "dump_band_rpm": "dump_band", "coils_enabled": "coils", "fsw_mode": "mode"}


def load_experiment_settings(path: str | Path | None = None) -> dict[str, Any]:
    import yaml
    p = Path(path) if path is not None else config_dir() / "experiment.yaml"
    with open(p, encoding="utf-8") as f:
        return dict(yaml.safe_load(f).get("experiment") or {})


# ---------------------------------------------------------------------------------------------- hypotheses
@dataclass(frozen=True)
class Hypothesis:
    """One library effect at its fitted value: config keys -> values (parameter effects), or a model-form switch."""

    name: str
    values: Mapping[str, float] = field(default_factory=dict)
    on: bool = False

    def label(self) -> str:
        if self.values:
            return f"{self.name} " + ",".join(f"{k}={v:.6g}" for k, v in self.values.items())
        return f"{self.name} {'on' if self.on else 'off'}"


def hypotheses_from_report(rep: DiagnosisReport, library: Mapping[str, Effect]) -> tuple[Hypothesis, Hypothesis]:
    """The two rivals of an "ambiguous between X and Y" report, each at its own fitted value (report order)."""
    names = list(rep.verdict.effects)
    fits = rep.fits
    if rep.verdict.kind != "ambiguous" or len(names) < 2:
        raise MagsatError("the report is not 'ambiguous between X and Y'")
    out = []
    for n in names[:2]:
        e = library.get(n)
        f = fits.get(n)
        if e is None or f is None:
            raise MagsatError(f"the report carries no fitted value for the rival {n!r}")
        if e.kind == "parameter":
            out.append(Hypothesis(n, {k.key: float(val) for k, val in zip(e.keys, f["value"])}))
        else:
            out.append(Hypothesis(n, {}, float(f["value"][0]) > 0.5))
    return out[0], out[1]


def _overrides(h: Hypothesis, library: Mapping[str, Effect]) -> tuple[dict[str, float], dict[str, Any]]:
    """(per-member overrides, call-wide config overrides) of a hypothesis."""
    e = library[h.name]
    if e.kind == "parameter":
        return dict(h.values), {}
    if not h.on:
        return {}, {}
    if e.batch_override:
        return dict(e.batch_override), {}
    return {}, dict(e.switch)


def _param_members(h: Hypothesis, library: Mapping[str, Effect]) -> list[tuple[dict[str, float], dict[str, Any], float]]:
    """Finite-difference members of a hypothesis's own parameters: (member overrides, call-wide overrides, step)."""
    e = library[h.name]
    base, glob = _overrides(h, library)
    out = []
    if e.kind == "parameter":
        for k in e.keys:
            v = float(h.values.get(k.key, k.nominal))
            s = float(k.step)
            try:
                validate_value(k.key, v + s)
            except MagsatError:
                s = -s
            m = dict(base)
            m[k.key] = v + s
            out.append((m, glob, s))
    elif h.on:                      # amplitude column: on minus off, per unit amplitude
        out.append(({k: 0.0 for k in e.batch_override}, {}, -1.0) if e.batch_override else ({}, {}, -1.0))
    else:
        m = dict(e.batch_override) if e.batch_override else {}
        out.append((m, {} if e.batch_override else dict(e.switch), 1.0))
    return out


# ---------------------------------------------------------------------------------------------- plans
@dataclass
class Plan:
    name: str
    commands: list[tuple[float, str, Any]]      # (t_s from the new flight's start, core command name, value)
    separation: dict[str, Any] = field(default_factory=dict)


def _check_command(name: str, value: Any, model: Params) -> Any:
    """Range-check one ground command like the flight logic (config/schema.yaml; boom up to its maximum)."""
    v = validate_value(COMMAND_KEYS[name], value)
    if name == "boom_length_m" and float(v) > float(model["trim_boom_length_max_m"]):
        raise CommandError(f"boom_length_m: {v!r} m is out of range [0.0, {model['trim_boom_length_max_m']}]")
    return v


def final_settings(flight: FlightData, model: Params, defaults: Mapping[str, Any]) -> dict[str, Any]:
    """Ground settings in force at the end of the old flight (boom from its telemetry), for the new flight's t = 0.

    ``defaults``: the settings a new ``magsat flight`` would otherwise command at t = 0 (default_commands)."""
    s: dict[str, Any] = dict(defaults)
    for _, name, value in sorted(flight.commands, key=lambda c: c[0]):
        if name in COMMAND_KEYS:
            s[name] = value
    boom = flight.boom_at(flight.t_end_s)
    if np.isfinite(boom):
        s["boom_length_m"] = round(float(boom), 3)
    return {k: _check_command(k, v, model) for k, v in s.items()}


def candidate_plans(start: Mapping[str, Any], seg_t_s: Sequence[float], model: Params,
                    st: Mapping[str, Any]) -> list[Plan]:
    """The candidate command sequences (config/experiment.yaml); ``seg_t_s``: segment start times (s), [0, ...]."""
    d = float(st.get("command_delay_s", 60.0))
    t1 = seg_t_s[1] + d if len(seg_t_s) > 1 else None
    t2 = seg_t_s[2] + d if len(seg_t_s) > 2 else None
    t0_cmds = [(0.0, n, v) for n, v in start.items()]
    L0 = float(start.get("boom_length_m", model["trim_boom_length_initial_m"]))
    lo, hi = (float(x) for x in st.get("boom_envelope_m", [0.0, model["trim_boom_length_max_m"]]))
    hi = min(hi, float(model["trim_boom_length_max_m"]))
    plans = [Plan("hold every setting (no experiment)", list(t0_cmds))]
    if t1 is None:
        return plans

    def boom(x: float) -> float | None:
        v = round(L0 + x, 3)
        return v if lo <= v <= hi and abs(v - L0) > 1e-6 else None

    for dx in st.get("boom_steps_m", []):
        v = boom(float(dx))
        if v is not None:
            plans.append(Plan(f"boom {L0:g} -> {v:g} m", t0_cmds + [(t1, "boom_length_m", v)]))
    if t2 is not None:
        for a, b in st.get("boom_staircases_m", []):
            va, vb = boom(float(a)), boom(float(b))
            if va is not None and vb is not None:
                plans.append(Plan(f"boom {L0:g} -> {va:g} -> {vb:g} m",
                                  t0_cmds + [(t1, "boom_length_m", va), (t2, "boom_length_m", vb)]))
    b0 = float(start.get("pitch_bias_deg", model["pitch_bias_deg"]))
    for db in st.get("pitch_bias_steps_deg", []):
        v = round(b0 + float(db), 3)
        plans.append(Plan(f"pitch bias {b0:g} -> {v:g} deg", t0_cmds + [(t1, "pitch_bias_deg", v)]))
    if st.get("coils_off_test") and t2 is not None:
        plans.append(Plan("coils off for one segment", t0_cmds + [(t1, "coils_enabled", False),
                                                                  (t2, "coils_enabled", True)]))
    if "rollyaw_bound_test_deg" in st:
        v = float(st["rollyaw_bound_test_deg"])
        plans.append(Plan(f"roll-yaw bound -> {v:g} deg", t0_cmds + [(t1, "rollyaw_error_bound_deg", v)]))
    if "dump_band_test_rpm" in st:
        v = float(st["dump_band_test_rpm"])
        plans.append(Plan(f"dump band -> {v:g} rpm", t0_cmds + [(t1, "dump_band_rpm", v)]))
    for p in plans:                       # every command as the flight logic would check it
        p.commands = [(t, n, _check_command(n, v, model)) for t, n, v in p.commands]
    return plans


# ---------------------------------------------------------------------------------------------- the console script
def _console_value(name: str, value: Any) -> str:
    if name == "coils_enabled":
        return "on" if value else "off"
    if name == "fsw_mode":
        return str(value)
    return f"{float(value):.6g}"


def format_script(plan: Plan, header: Sequence[str] = ()) -> str:
    """The plan as the ground console's timed script (``magsat-ground --script FILE``: 'at <t_s> <command>')."""
    lines = [f"# {h}" for h in header]
    for t, name, value in sorted(plan.commands, key=lambda c: c[0]):
        lines.append(f"at {t:g} {_CONSOLE_WORD[name]} {_console_value(name, value)}")
    return "\n".join(lines) + "\n"


def script_commands(text: str, params: Params, source: str = "--commands-script") -> list[tuple[float, str, Any]]:
    """Console script text -> ground commands (t_s, core name, value), parsed and range-checked by the console's
    own parser (core/ground_commands.py ``parse_script``); run control lines (pause, run_until, fault, ...) are refused."""
    from ..core.ground_commands import parse_script
    try:
        entries = parse_script(text, params)
    except CommandError as exc:
        raise CommandError(f"{source}: {exc}") from None
    out = []
    for t, cmd in entries:
        if cmd.is_control:
            raise CommandError(f"{source}: '{cmd.word}' at {t:g} s is console run control, not a ground command "
                               f"(valid: {', '.join(_CONSOLE_WORD.values())})")
        out.append((float(t), cmd.name, cmd.value))
    return out


_HYP = re.compile(r"^#\s*hypothesis:\s*(\S+)\s+(.*)$")


def read_script_header(text: str, library: Mapping[str, Effect]) -> tuple[list[Hypothesis], dict[str, float]]:
    """The hypotheses ('# hypothesis: NAME key=value,...' or 'NAME on') and the predicted separations
    ('# predicted: truth NAME d=...') written by ``--experiment-out``."""
    hyps: list[Hypothesis] = []
    pred: dict[str, float] = {}
    for raw in text.splitlines():
        m = _HYP.match(raw.strip())
        if m:
            name, rest = m.group(1), m.group(2).strip()
            if name not in library:
                raise MagsatError(f"experiment script: unknown effect {name!r} in {raw.strip()!r}")
            if rest in ("on", "off"):
                hyps.append(Hypothesis(name, {}, rest == "on"))
            else:
                vals = {}
                for item in rest.split(","):
                    k, _, v = item.partition("=")
                    try:
                        vals[k.strip()] = float(v)
                    except ValueError:
                        raise MagsatError(f"experiment script: {raw.strip()!r} is not 'NAME key=value,...'") from None
                hyps.append(Hypothesis(name, vals))
        pm = re.match(r"^#\s*predicted:\s*truth\s+(\S+)\s+d=([0-9.eE+-]+)", raw.strip())
        if pm:
            pred[pm.group(1)] = float(pm.group(2))
    if len(hyps) != 2:
        raise MagsatError("experiment script: expected two '# hypothesis:' lines (written by --experiment-out)")
    return hyps, pred


# ---------------------------------------------------------------------------------------------- the design
def _arc_grid(model: Params, cfg: Any, span_s: float, train_s: float) -> tuple[list[tuple[float, float]], float]:
    """The diagnoser's arcs of a flight starting at t = 0 (baseline.plan_arcs' grid) within the training span."""
    bin_s = float(cfg.bin_s)
    n_bins = max(int(round(cfg.arc_orbits * orbit_period_s(model) / bin_s)), 4)
    n_train = int(np.searchsorted(np.arange(0.0, span_s, bin_s), train_s - 1e-6))
    arcs = []
    for a in range(0, n_train, n_bins):
        b = min(a + n_bins, n_train)
        if b - a < n_bins // 2:
            break
        arcs.append((a * bin_s, b * bin_s))
    return arcs, n_bins * bin_s


def _in_force(plan: Plan, t0: float, t1: float) -> tuple[list[tuple[float, str, Any]], list[tuple[float, str, Any]]]:
    """(settings in force at t0 as commands at 0, commands inside (t0, t1) relative to t0)."""
    s: dict[str, Any] = {}
    inside = []
    for t, n, v in sorted(plan.commands, key=lambda c: c[0]):
        if t <= t0:
            s[n] = v
        elif t < t1:
            inside.append((t - t0, n, v))
    return [(0.0, n, v) for n, v in s.items()], inside


def _default_value(p: Params, key: str) -> float:
    if key == "srp_scale":
        return 1.0 if p["srp_enabled"] else 0.0
    return float(p[key])


def _member_specs(hx: Hypothesis, hy: Hypothesis, library: Mapping[str, Effect]) -> list[dict[str, Any]]:
    """Members per plan: X, Y, X's and Y's parameter steps, the nuisance members (around X)."""
    ox, gx = _overrides(hx, library)
    oy, gy = _overrides(hy, library)
    specs: list[dict[str, Any]] = [{"role": "X", "ov": ox, "glob": gx}, {"role": "Y", "ov": oy, "glob": gy}]
    for role, h in (("dX", hx), ("dY", hy)):
        for m, g, s in _param_members(h, library):
            specs.append({"role": role, "ov": m, "glob": g, "step": s})
    for key, dstep in NUISANCE_KEYS:
        specs.append({"role": "N", "ov": ox, "glob": gx, "nuis": {key: dstep}, "step": dstep})
    return specs


def _run_arc(simulate: Callable[..., Any], base: Params, t0: float, t1: float, plans: Sequence[Plan],
             specs: Sequence[Mapping[str, Any]], x_start: np.ndarray, record_every: int,
             bin_s: float) -> tuple[np.ndarray, np.ndarray, int, int]:
    """One arc for every plan x member: binned channels (P, S, n_bins, C) and X's final state per plan (P, NX)."""
    p = arc_params(base, t0)
    P, S = len(plans), len(specs)
    edges = np.arange(0.0, (t1 - t0) + 0.5 * bin_s, bin_s)
    out = np.full((P, S, edges.size - 1, len(CHANNELS)), np.nan)
    x_end = np.full_like(x_start, np.nan)
    groups: dict[tuple, list[tuple[int, int]]] = {}
    for j, sp in enumerate(specs):
        key = tuple(sorted((k, repr(v)) for k, v in sp["glob"].items()))
        groups.setdefault(key, []).extend((i, j) for i in range(P))
    calls = steps = 0
    cmds = [_in_force(pl, t0, t1) for pl in plans]
    for mem in groups.values():
        glob = dict(specs[mem[0][1]]["glob"])
        pg = p.replace(**glob) if glob else p
        keys = sorted({k for _, j in mem for k in specs[j]["ov"]})
        mo = {k: np.array([specs[j]["ov"].get(k, _default_value(pg, k)) for _, j in mem], dtype=float) for k in keys}
        x0 = np.stack([perturbed_state(x_start[i], specs[j].get("nuis", {})) for i, j in mem])
        mc = [cmds[i][0] + cmds[i][1] for i, _ in mem]
        res = simulate(pg, (t1 - t0) / 86400.0, seeds=[0] * len(mem), member_overrides=mo,
                       record_every=record_every, initial_x=x0, member_commands=mc)
        calls += 1
        steps += len(mem) * int(round((t1 - t0) / float(p["control_period_s"])))
        ch = sim_channels(res, edges)
        fx = np.asarray(res.final_x)
        for b, (i, j) in enumerate(mem):
            out[i, j] = ch[b]
            if specs[j]["role"] == "X":
                x_end[i] = fx[b]
    return out, x_end, calls, steps


def _arcs_for(ch: np.ndarray, specs: Sequence[Mapping[str, Any]], truth: str, model_role: str, dmodel: str,
              scale: np.ndarray, fit_idx: Sequence[int], settle_bins: int) -> Any:
    """linear.Arc of truth minus model (noise units), nuisance and the model's own parameter columns."""
    from .linear import Arc
    ix = {s["role"]: j for j, s in enumerate(specs) if s["role"] in ("X", "Y")}
    sc = scale[list(fit_idx)]
    y = ch[ix[truth]][:, fit_idx]
    m = ch[ix[model_role]][:, fit_idx]
    resid = (y - m)
    names = [CHANNELS[c] for c in fit_idx]
    if "ra_deg" in names:
        j = names.index("ra_deg")
        resid[:, j] = (resid[:, j] + 180.0) % 360.0 - 180.0
    resid = resid / sc
    base = ch[ix["X"]][:, fit_idx]
    nuis = [(ch[j][:, fit_idx] - base) / s["step"] / sc for j, s in enumerate(specs) if s["role"] == "N"]
    n = resid.shape[0]
    if "wheel_rpm" in names:
        w = np.zeros((n, len(names)))
        w[:, names.index("wheel_rpm")] = 1.0
        nuis.append(w)
    cols = [(ch[j][:, fit_idx] - m) / s["step"] / sc for j, s in enumerate(specs) if s["role"] == dmodel]
    use = np.arange(n) >= settle_bins
    return Arc(np.zeros(n), np.zeros(n), np.zeros(n), resid, np.stack(nuis, axis=2),
               np.stack(cols, axis=2) if cols else np.zeros((n, len(names), 0)), use)


def _distance(arcs: Sequence[Any], ar: Sequence[Any]) -> float:
    """|| P_perp W r || over the arcs: nuisance projected per arc, the model's own columns over all arcs."""
    from .linear import _project, _stack_whitened
    rs, Ss = [], []
    for a in arcs:
        r, N, S = _stack_whitened(a, ar)
        r, S, _ = _project(r, N, S)
        rs.append(r)
        Ss.append(S)
    if not rs:
        return 0.0
    r = np.concatenate(rs)
    S = np.concatenate(Ss, axis=0)
    if S.shape[1]:
        beta = np.linalg.lstsq(S, r, rcond=None)[0]
        r = r - S @ beta
    return float(math.sqrt(max(float(r @ r), 0.0)))


def noise_model(flight: FlightData, model: Params, library: Mapping[str, Effect], cfg: Any, h: Hypothesis,
                simulate: Callable[..., Any] | None = None, progress: Callable[[str], None] | None = None
                ) -> tuple[Any, list[Any]]:
    """The diagnoser (pipeline.Diagnoser) on a flight and the AR noise models of its residual at hypothesis h,
    after the per-arc nuisance fit (``linear.fit_noise_models`` on ``general_residuals``). Not the band and phase
    columns of the diagnoser's structure tests: on a few arcs their joint fit leaves the power-on transient of the
    first arc in the AR innovation variance (15-65 times the noise in RA and Dec on a 0.4-day flight)."""
    from .linear import fit_noise_models, general_residuals
    from dataclasses import replace

    from .model import Diagnoser, Theta
    d = Diagnoser(flight, model, library, replace(cfg, effects=None), simulate, progress)
    runs = d.run_all(d.train, _theta(h, library, Theta), [], "noise model")
    arcs, _, _, _ = d.make_arcs(d.train, runs, d.fit_idx, [], struct=False)
    return d, fit_noise_models(general_residuals(arcs))


def _theta(h: Hypothesis, library: Mapping[str, Effect], Theta: Any) -> Any:
    t = Theta()
    if library[h.name].kind == "parameter":
        t.values.update(h.values)
    elif h.on:
        t.switches.add(h.name)
    return t


def design_for_report(rep: Any, flight: FlightData, model: Params, library: Mapping[str, Effect], cfg: Any,
                      days: float | None = None, progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """``design_experiment`` for an ambiguous report's two hypotheses, from the flight's default power-on commands
    and config/experiment.yaml (what ``magsat diagnose --propose-experiment`` designs)."""
    from .flight import default_commands, flight_settings
    hx, hy = hypotheses_from_report(rep, library)
    defaults = {n: val for _, n, val in default_commands(model, flight_settings())}
    return design_experiment(flight, model, library, cfg, hx, hy, days, defaults, load_experiment_settings(),
                             progress=progress)


def design_experiment(flight: FlightData, model: Params, library: Mapping[str, Effect], cfg: Any,
                      hx: Hypothesis, hy: Hypothesis, days: float | None = None, start_defaults: Mapping[str, Any] | None = None,
                      settings: Mapping[str, Any] | None = None, simulate: Callable[..., Any] | None = None,
                      progress: Callable[[str], None] | None = None, plans: Sequence[Plan] | None = None
                      ) -> dict[str, Any]:
    """Rank the candidate plans by predicted separation; returns the design (winner first)."""
    import time
    from datetime import timedelta
    t_wall = time.perf_counter()
    if simulate is None:
        from ..sim import simulate as _sim
        simulate = _sim
    st = dict(load_experiment_settings() if settings is None else settings)
    lib = {n: library[n] for n in (hx.name, hy.name)}
    d, ar = noise_model(flight, model, lib, cfg, hx, simulate, progress)
    span0 = flight.t_end_s / 86400.0
    lo, hi = (float(x) for x in st.get("default_days", [0.5, 2.0]))
    days = float(days) if days is not None else min(max(span0, lo), hi)
    if not (0.1 <= days <= 10.0):
        raise MagsatError(f"--experiment-days: {days!r} is out of range [0.1, 10]")
    epoch = (d.model.epoch + timedelta(seconds=float(flight.t_end_s))).strftime("%Y-%m-%dT%H:%M:%S")
    new_model = baseline_params(model.replace(epoch_utc=epoch))
    span_s = days * 86400.0
    # the new flight's training span: --train where it is shorter than the new flight, else the default share
    train_s = float(cfg.train_days) * 86400.0 if cfg.train_days is not None and cfg.train_days * 86400.0 < span_s \
        else span_s * (1.0 - float(cfg.holdout_fraction))
    arcs, arc_s = _arc_grid(new_model, cfg, span_s, train_s)
    if len(arcs) < 2:
        raise MagsatError(f"--experiment-days: {days:g} d gives {len(arcs)} training arc(s) of {arc_s / 3600:.2f} h; "
                          "need >= 2")
    nseg = max(1, min(int(st.get("segments", 3)), len(arcs)))
    seg_idx = np.unique(np.round(np.linspace(0, len(arcs), nseg + 1)).astype(int))[:-1]
    seg_t = [arcs[i][0] for i in seg_idx]
    start = final_settings(flight, model, start_defaults or {})
    plans = list(plans) if plans is not None else candidate_plans(start, seg_t, model, st)
    specs = _member_specs(hx, hy, lib)
    from ..sim.plant import initial_state
    p_start = new_model.replace(trim_boom_length_initial_m=float(start.get("boom_length_m",
                                                                          new_model["trim_boom_length_initial_m"])))
    x = np.stack([initial_state(p_start)] * len(plans))
    counted = set(range(len(arcs)))
    if len(arcs) > cfg.max_fit_arcs:
        counted = set(np.unique(np.round(np.linspace(0, len(arcs) - 1, cfg.max_fit_arcs)).astype(int)).tolist())
    settle = int(math.ceil(cfg.settle_s / cfg.bin_s - 1e-9))
    per_plan: list[dict[str, list[Any]]] = [{"XY": [], "YX": [], "differ": [], "fires": [], "exc": []}
                                            for _ in plans]
    calls = steps = 0
    ci = CH["coil_duty"]
    for k, (t0, t1) in enumerate(arcs):
        ch, x, c_, s_ = _run_arc(simulate, new_model, t0, t1, plans, specs, x, int(cfg.record_every), float(cfg.bin_s))
        calls += c_
        steps += s_
        if progress:
            progress(f"experiment design: arc {k + 1}/{len(arcs)} ({len(plans)} plans x {len(specs)} members)")
        if k not in counted:
            continue
        c_hold = np.nan_to_num(ch[0, 0, :, ci]) > 0          # plans[0]: hold every setting
        for i in range(len(plans)):
            cx = np.nan_to_num(ch[i, 0, :, ci]) > 0
            cy = np.nan_to_num(ch[i, 1, :, ci]) > 0
            ry = ch[i, :2, :, [CH["roll_deg"], CH["yaw_deg"]]]
            per_plan[i]["exc"].append(float(np.nanmax(np.abs(ry))))
            if np.any((cx | cy) & ~c_hold):
                per_plan[i]["fires"].append(k)
            if np.any(cx != cy):
                per_plan[i]["differ"].append(k)
                continue
            per_plan[i]["XY"].append(_arcs_for(ch[i], specs, "X", "Y", "dY", d.scale, d.fit_idx, settle))
            per_plan[i]["YX"].append(_arcs_for(ch[i], specs, "Y", "X", "dX", d.scale, d.fit_idx, settle))
    # a plan may take roll and yaw as far as holding every setting does, where that is beyond excursion_max_deg
    exc_hold = max(per_plan[0]["exc"]) if per_plan[0]["exc"] else 0.0
    exc_max = max(float(st.get("excursion_max_deg", 5.0)), exc_hold)
    for i, pl in enumerate(plans):
        dxy = _distance(per_plan[i]["XY"], ar)
        dyx = _distance(per_plan[i]["YX"], ar)
        exc = max(per_plan[i]["exc"]) if per_plan[i]["exc"] else 0.0
        why = []
        if per_plan[i]["fires"]:
            why.append(f"coil firings the hold has not (arcs {', '.join(str(k + 1) for k in per_plan[i]['fires'])})")
        if exc > exc_max:
            why.append(f"roll/yaw up to {exc:.2g} deg > {exc_max:.2g} deg")
        pl.separation = {"truth_" + hx.name: dxy, "truth_" + hy.name: dyx, "min": min(dxy, dyx),
                         "arcs_counted": len(per_plan[i]["XY"]), "arcs_coil_decisions_differ": per_plan[i]["differ"],
                         "max_roll_yaw_deg": exc, "admissible": not why, "not_admissible_because": "; ".join(why)}
    order = sorted(range(len(plans)), key=lambda i: (not plans[i].separation["admissible"],
                                                     -plans[i].separation["min"]))
    hold = plans[0]
    lr = float(cfg.settings.ambiguity_lr)
    return {"hypotheses": [hx, hy], "plans": [plans[i] for i in order], "hold": hold, "days": days,
            "epoch_utc": epoch, "arc_s": arc_s, "arcs": len(arcs), "train_days": train_s / 86400.0,
            "segment_starts_s": seg_t, "ambiguity_lr": lr, "resolves_above": math.sqrt(lr),
            "noise": {"channels": list(d.fit_names), "ar_order": [m.order for m in ar]},
            "cost": {"wall_s": time.perf_counter() - t_wall, "simulator_calls": calls + d.sims,
                     "member_steps": steps + d.member_steps}}


# ---------------------------------------------------------------------------------------------- realized
def realized_separation(flight: FlightData, model: Params, library: Mapping[str, Effect], cfg: Any,
                        hx: Hypothesis, hy: Hypothesis, simulate: Callable[..., Any] | None = None,
                        progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """On a (new) flight: each hypothesis refitted linearly in its own parameters on the diagnoser's training arcs,
    nuisance per arc; LR = cost_Y - cost_X (whitened sums of squares, one noise metric). Positive favours X."""
    from .linear import fit_noise_models, general_residuals
    from .model import Diagnoser, Theta
    from dataclasses import replace
    lib = {n: library[n] for n in (hx.name, hy.name)}
    d = Diagnoser(flight, model, lib, replace(cfg, effects=None), simulate, progress)
    runs, pids = {}, {}
    for h in (hx, hy):
        e = lib[h.name]
        pids[h.name] = [k.key for k in e.keys] if e.kind == "parameter" else [h.name]
        runs[h.name] = d.run_all(d.train, _theta(h, lib, Theta), pids[h.name], f"realized separation: {h.name}")
    ars, raw = {}, {}
    for h in (hx, hy):
        plain, _, _, _ = d.make_arcs(d.train, runs[h.name], d.fit_idx, [], struct=False)
        gr = general_residuals(plain)
        ars[h.name] = fit_noise_models(gr)
        raw[h.name] = sum(float(np.nansum(np.concatenate(g) ** 2)) for g in gr)
    best = min(raw, key=raw.get)
    ar = ars[best]
    cost = {}
    for h in (hx, hy):
        arcs, _, _, _ = d.make_arcs(d.train, runs[h.name], d.fit_idx, pids[h.name], struct=False)
        cost[h.name] = _distance(arcs, ar) ** 2
    lr = cost[hy.name] - cost[hx.name]
    return {"lr": lr, "separation": math.copysign(math.sqrt(abs(lr)), lr), "cost": cost, "favours": hx.name
            if lr > 0 else hy.name, "arcs": len(d.train), "noise_from": best}
