"""The experiment design as a user reads it: the plan's JSON form, the header of the console script that carries
the two hypotheses and their predicted separations, the text block of ``magsat diagnose --propose-experiment``
and that of ``--experiment-check``."""
from __future__ import annotations

from typing import Any, Mapping, Sequence

from .experiment import Hypothesis, Plan, format_script

__all__ = ["design_json", "script_header", "format_design", "format_check"]


def design_json(des: Mapping[str, Any]) -> dict[str, Any]:
    def plan(p: Plan) -> dict[str, Any]:
        return {"name": p.name, "commands": [[t, n, v] for t, n, v in p.commands], "separation": p.separation,
                "script": format_script(p)}
    hx, hy = des["hypotheses"]
    w = des["plans"][0].separation
    return {"needed": True, "resolvable": bool(w["admissible"] and w["min"] > des["resolves_above"]), "hypotheses": [{"effect": h.name, "values": dict(h.values), "on": h.on} for h in (hx, hy)],
            "winner": plan(des["plans"][0]), "runners_up": [plan(p) for p in des["plans"][1:]],
            "hold": plan(des["hold"]),
            **{k: des[k] for k in ("days", "epoch_utc", "arc_s", "arcs", "train_days", "segment_starts_s",
                                   "ambiguity_lr", "resolves_above", "noise", "cost")}}


def script_header(des: Mapping[str, Any]) -> list[str]:
    hx, hy = des["hypotheses"]
    w = des["plans"][0]
    s = w.separation
    return [f"experiment separating {hx.name} from {hy.name} (magsat diagnose --propose-experiment): {w.name}",
            f"times: s from the start of the new flight; designed for a {des['days']:g}-day flight from "
            f"{des['epoch_utc']} (the end of the diagnosed one)",
            f"hypothesis: {_hyp_text(hx)}", f"hypothesis: {_hyp_text(hy)}",
            f"predicted: truth {hx.name} d={s['truth_' + hx.name]:.3g} noise units",
            f"predicted: truth {hy.name} d={s['truth_' + hy.name]:.3g} noise units",
            f"doing nothing: d={des['hold'].separation['min']:.3g}; the verdict is no longer ambiguous above "
            f"d={des['resolves_above']:.3g} (likelihood-ratio gap {des['ambiguity_lr']:g})"]


def _hyp_text(h: Hypothesis) -> str:
    if h.values:
        return f"{h.name} " + ",".join(f"{k}={v:.8g}" for k, v in h.values.items())
    return f"{h.name} {'on' if h.on else 'off'}"


def format_design(des: Mapping[str, Any], n_runners: int = 3) -> str:
    hx, hy = des["hypotheses"]
    w = des["plans"][0]
    ok = w.separation["admissible"] and w.separation["min"] > des["resolves_above"]
    if not ok:
        return "\n".join(["", f"EXPERIMENT separating {hx.name} from {hy.name}: no admissible plan of "
                               f"config/experiment.yaml separates them (best admissible: "
                               f"{w.name if w.separation['admissible'] else 'none'}, predicted separation "
                               f"{w.separation['min']:.3g}, needed {des['resolves_above']:.3g})"])
    lines = ["", f"EXPERIMENT separating {hx.name} from {hy.name}: {w.name}",
             f"  a {des['days']:g}-day flight from {des['epoch_utc']}; plan times in s from its start "
             f"(segments start at {', '.join(f'{t:g}' for t in des['segment_starts_s'])} s; "
             f"{des['arcs']} training arcs of {des['arc_s'] / 3600:.2f} h)",
             f"  predicted separation (noise units, after each hypothesis refits its own parameters): "
             f"truth {hx.name} {w.separation['truth_' + hx.name]:.3g}, truth {hy.name} "
             f"{w.separation['truth_' + hy.name]:.3g}; doing nothing {des['hold'].separation['min']:.3g}; "
             f"resolved above {des['resolves_above']:.3g}",
             "  script (magsat-ground --script FILE, or magsat flight ... --commands-script FILE):"]
    lines += ["    " + ln for ln in format_script(w).splitlines()]
    if n_runners > 0 and len(des["plans"]) > 1:
        lines.append("  runners-up (predicted separation, the smaller of the two truths):")
        for p in des["plans"][1:1 + n_runners]:
            lines.append(f"    {p.separation['min']:8.3g}  {p.name}")
        bad = [p for p in des["plans"] if not p.separation["admissible"]]
        if bad:
            lines.append(f"  not admissible ({len(bad)}): " + "; ".join(
                f"{p.name} ({p.separation['not_admissible_because']})" for p in bad[:4]))
    c = des["cost"]
    lines.append(f"  design cost: {c['wall_s']:.1f} s wall, {c['simulator_calls']} batched simulator calls, "
                 f"{c['member_steps'] / 1e6:.1f} M member-steps")
    return "\n".join(lines)


def format_check(chk: Mapping[str, Any], hyps: Sequence[Hypothesis]) -> str:
    """One block: the realized separation on these data beside the plan's prediction."""
    hx, hy = hyps
    pred = chk.get("predicted") or {}
    fav = chk["favours"]
    p = pred.get(fav)
    return (f"\nEXPERIMENT CHECK ({hx.name} vs {hy.name}, each refitted in its own parameters on {chk['arcs']} "
            f"training arcs): likelihood-ratio gap {abs(chk['lr']):.4g} in favour of {fav}, realized separation "
            f"{abs(chk['separation']):.3g} noise units"
            + (f" (predicted for truth {fav}: {p:.3g})" if p is not None else ""))
