"""Command-level functions (the CLI's logic, callable from tests): flight, diagnose, and their reports."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from ..core.errors import MagsatError
from ..core.params import Params
from .bagio import read_flight, write_flight_bag
from .effects import load_effects, load_settings, nominal_config_path, nominal_params, parse_effects_arg
from .flight import generate_flight, write_manifest
from .pipeline import DiagnosisConfig, diagnose
from .report import format_report, write_figures
from .result import DiagnosisReport
from .trim import zero_bias_boom_length_m

__all__ = ["run_flight", "run_diagnose", "add_trim_lengths", "parse_commands_arg",
           "read_commands_script"]


def parse_commands_arg(text: str | None) -> list[tuple[float, str, Any]]:
    """``T:NAME=VALUE,...`` (T in s since the epoch) -> ground commands, each range-checked like the flight logic."""
    from ..core.params import validate_value
    from .baseline import COMMAND_KEYS
    out: list[tuple[float, str, Any]] = []
    for item in (text or "").split(","):
        item = item.strip()
        if not item:
            continue
        try:
            t_txt, rest = item.split(":", 1)
            name, val = rest.split("=", 1)
            t = float(t_txt)
        except ValueError:
            raise MagsatError(f"--commands: {item!r} is not T:NAME=VALUE (e.g. 0:boom_length_m=4.7)") from None
        name = name.strip()
        if name not in COMMAND_KEYS:
            raise MagsatError(f"--commands: unknown command {name!r}; known: {', '.join(COMMAND_KEYS)}")
        raw = val.strip()
        value: Any = raw if name == "fsw_mode" else (raw.lower() in ("1", "true", "on") if name == "coils_enabled"
                                                        else float(raw))
        validate_value(COMMAND_KEYS[name], value)
        if t < 0:
            raise MagsatError(f"--commands: time {t} s is before the epoch")
        out.append((t, name, value))
    return sorted(out, key=lambda c: c[0])


def read_commands_script(path: str, params: Params) -> list[tuple[float, str, Any]]:
    """A ground-console script file ('at <t_s> <command>' lines, times in s from the flight's start) -> ground
    commands, parsed and range-checked by the console's own parser."""
    from .experiment import script_commands
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise MagsatError(f"--commands-script: cannot read {path}: {getattr(exc, 'strerror', None) or exc}") from None
    return script_commands(text, params, f"--commands-script {path}")


def run_flight(effects: str | None, days: float, epoch: str | None, seed: int, out: str,
               manifest: str | None = None, model: str | None = None, csv: bool = False,
               progress: Any = None, commands: str | None = None,
               commands_script: str | None = None) -> dict[str, Any]:
    """`magsat flight`: truth -> telemetry -> bag (or CSV); the labels go to the manifest file only."""
    from .flight import with_default_commands
    lib = load_effects()
    ov = parse_effects_arg(effects, lib)
    base = nominal_params(model)
    out_p = Path(out)
    if out_p.exists():
        raise MagsatError(f"{out_p} exists already, not overwriting")
    user = parse_commands_arg(commands)
    if commands_script:
        user = sorted(user + read_commands_script(commands_script, base), key=lambda c: c[0])
    cmds = with_default_commands(base.replace(epoch_utc=epoch) if epoch else base, user) if user else None
    fd, man = generate_flight(ov, days, epoch, seed, base, commands=cmds, progress=progress)
    if csv or out_p.suffix.lower() == ".csv":
        from .flightdata import write_flight_csv
        write_flight_csv(fd, out_p)
        counts = {"csv_rows": int(fd.t_s.size)}
    else:
        counts = write_flight_bag(fd, out_p)
    man_path = Path(manifest) if manifest else out_p.with_name(out_p.name.rstrip("/") + ".manifest.json")
    man["output"] = str(out_p)
    write_manifest(man, man_path)
    return {"output": str(out_p), "manifest": str(man_path), "messages": counts, "days": days, "seed": seed,
            "epoch_utc": man["epoch_utc"], "gaps": man["gaps"],
            "definitive_samples": int(fd.t_s.size)}


def add_trim_lengths(rep: DiagnosisReport, model: Params) -> None:
    """For every fitted effect that moves the yaw bias torque, the zero-bias boom length before and after."""
    lib = load_effects()
    L0 = zero_bias_boom_length_m(model)
    for name, fit in rep.which["fit"].items():
        eff = lib.get(name)
        if eff is None or eff.kind != "parameter":
            continue
        ov = {p: v for p, v in zip(fit["params"], fit["value"])}
        try:
            L1 = zero_bias_boom_length_m(model.replace(**ov))
        except MagsatError:
            continue
        if abs(L1 - L0) > 1e-6:
            fit["nominal_zero_bias_boom_length_m"] = L0
            fit["zero_bias_boom_length_m"] = L1


def run_diagnose(bag: str, model: str | None = None, train_days: float | None = None,
                 holdout_days: float | None = None, figures: str | None = None, effects: str | None = None,
                 progress: Any = None, oracle: Mapping[str, Any] | None = None,
                 propose_experiment: bool = False, experiment_out: str | None = None,
                 experiment_days: float | None = None, experiment_check: str | None = None
                 ) -> tuple[DiagnosisReport, str]:
    """`magsat diagnose`: returns (report, text). ``propose_experiment``: when the verdict is "ambiguous between
    X and Y", the ground-command plan that separates them (diagnosis/experiment.py), also written to
    ``experiment_out``; ``experiment_check``: the realized separation of the hypotheses of such a plan file."""
    lib = load_effects()
    m = nominal_params(model) if model else nominal_params()
    if experiment_out is not None and not Path(experiment_out).resolve().parent.is_dir():
        raise MagsatError(f"--experiment-out: the directory of {experiment_out} does not exist")
    if experiment_days is not None and not (0.1 <= experiment_days <= 10.0):
        raise MagsatError(f"--experiment-days: {experiment_days!r} is out of range [0.1, 10]")
    check = None
    if experiment_check is not None:
        from .experiment import read_script_header
        try:
            check_text = Path(experiment_check).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise MagsatError(f"--experiment-check: cannot read {experiment_check}: "
                              f"{getattr(exc, 'strerror', None) or exc}") from None
        check = read_script_header(check_text, lib)
    fd = read_flight(bag, m["epoch_utc"])
    names = tuple(s.strip() for s in effects.split(",") if s.strip()) if effects else None
    for v, label in ((train_days, "--train"), (holdout_days, "--holdout")):
        if v is not None and not (0.0 < v <= 60.0):
            raise MagsatError(f"{label}: {v} days is out of range (0, 60]")
    if train_days is not None and train_days * 86400.0 >= fd.t_end_s:
        raise MagsatError(f"--train: {train_days} d is not shorter than the flight ({fd.t_end_s / 86400:.3f} d)")
    cfg = DiagnosisConfig.from_mapping(load_settings(), train_days=train_days, holdout_days=holdout_days,
                                       effects=names)
    rep = diagnose(fd, m, lib, cfg, progress=progress, oracle=oracle, keep_traces=figures is not None)
    rep.model = str(model or nominal_config_path())
    add_trim_lengths(rep, m)
    if figures is not None:
        rep.figures = write_figures(rep, figures)
    rep.traces = None
    text = format_report(rep)
    if check is not None:
        from .experiment import realized_separation
        from .experiment_text import format_check
        hyps, pred = check
        chk = realized_separation(fd, m, lib, cfg, hyps[0], hyps[1], progress=progress)
        chk["predicted"] = pred
        rep.experiment_check = chk
        text += "\n" + format_check(chk, hyps)
    if propose_experiment:
        exp, etext = _propose(rep, fd, m, lib, cfg, experiment_days, experiment_out, progress)
        rep.experiment = exp
        text += "\n" + etext
    return rep, text


def _propose(rep: DiagnosisReport, fd: Any, m: Params, lib: Mapping[str, Any], cfg: DiagnosisConfig,
             days: float | None, out: str | None, progress: Any) -> tuple[dict[str, Any], str]:
    from .experiment import design_for_report, format_script, load_experiment_settings
    from .experiment_text import design_json, format_design, script_header
    v = rep.verdict
    if v.kind != "ambiguous":
        return ({"needed": False, "reason": f"verdict {v.verdict!r} is not ambiguous"},
                f"\nno experiment needed: the verdict ({v.verdict}) is not ambiguous")
    st = load_experiment_settings()
    des = design_for_report(rep, fd, m, lib, cfg, days, progress)
    js = design_json(des)
    text = format_design(des, int(st.get("runners_up", 3)))
    if out is not None and not js["resolvable"]:
        text += f"\n  nothing written to {out}"
    elif out is not None:
        Path(out).write_text(format_script(des["plans"][0], script_header(des)), encoding="utf-8")
        js["written_to"] = str(out)
        text += f"\n  written to {out}"
    return js, text
