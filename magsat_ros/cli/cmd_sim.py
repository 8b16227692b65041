"""`magsat sim`: run the default scenario headless (plant + sensors + flight logic), summarize, save arrays."""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..core.errors import MagsatError
from .main import emit

__all__ = ["register", "run_sim", "summary_text"]

MAX_BATCH = 4096


def run_sim(days: float, seed: int, config: str | None, batch: int, out: str | None, record_every: int,
            show_progress: bool = True, faults: str | None = None) -> dict[str, Any]:
    """Run ``batch`` members (seeds seed, seed+1, ...) for ``days``; returns the summary report."""
    if not 0.0 < days <= 400.0:
        raise MagsatError(f"--days: {days!r} is out of range (0, 400]")
    if not 1 <= batch <= MAX_BATCH:
        raise MagsatError(f"--batch: {batch!r} is out of range [1, {MAX_BATCH}]")
    if not 0 <= seed <= 2 ** 32 - 1 - batch:
        raise MagsatError(f"--seed: {seed!r} is out of range [0, {2 ** 32 - 1 - batch}]")
    if record_every < 1:
        raise MagsatError(f"--record-every: {record_every!r} must be >= 1")
    if out is not None and not out.endswith(".npz"):
        raise MagsatError(f"--out: {out!r} must name a .npz file")
    from ..core.params import load_params
    from ..sim import simulate
    from ..sim.memory import check_batch

    params = load_params(config)
    check_batch(batch, int(round(days * 86400.0 / float(params["control_period_s"]))) // record_every + 1, "--batch")
    schedule = None
    if faults is not None:
        from ..core.faults import load_faults

        schedule = load_faults(faults)
    seeds = [seed + i for i in range(batch)]
    from ..core.progress import Progress
    with Progress("magsat sim", total=1.0, enabled=show_progress) as bar:
        res = simulate(params, days, seeds=seeds, record_every=record_every, faults=schedule,
                       progress=(lambda f: bar.update(done=f)) if show_progress else None)
    report = res.summary()
    report["config"] = params.source
    report["timing"] = res.meta.get("timing", {})
    report["reentry"] = res.meta.get("reentry")
    if schedule is not None:
        report["faults"] = faults
        report["fault_events"] = [{k: e[k] for k in ("t_s", "fault", "phase", "spec")}
                                  for e in res.meta.get("fault_events", [])]
    if out is not None:
        report["out"] = str(res.save_npz(Path(out)))
    return report


def summary_text(rep: dict[str, Any]) -> str:
    lines = [f"magsat sim: {rep['days']:g} days at {rep['control_period_s']:g} s, {rep['batch']} member(s), "
             f"{rep['steps']} steps each"]
    for m in rep["members"]:
        lines += [
            f"  seed {m['seed']}:",
            f"    pitch error vs bias : mean {m['pitch_error_mean_deg']:+.3f} deg, std {m['pitch_error_std_deg']:.3f} deg, "
            f"max |.| {m['pitch_error_max_abs_deg']:.3f} deg",
            f"    wheel speed         : {m['wheel_speed_min_rpm']:.0f} .. {m['wheel_speed_max_rpm']:.0f} rpm",
            f"    momentum dumps      : {m['dump_count']} (duty {100 * m['dump_duty']:.1f} %)",
            f"    coil duty x/y/z     : {100 * m['coil_duty_x']:.1f} / {100 * m['coil_duty_y']:.1f} / "
            f"{100 * m['coil_duty_z']:.1f} %",
            f"    pitch axis vs NON   : RA {m['ra_rel_non_min_deg']:+.2f} .. {m['ra_rel_non_max_deg']:+.2f} deg, "
            f"Dec {m['dec_rel_non_min_deg']:+.2f} .. {m['dec_rel_non_max_deg']:+.2f} deg",
        ]
        if len(rep["members"]) > 8 and m is rep["members"][7]:
            lines.append(f"  ... {len(rep['members']) - 8} more members in --json")
            break
    if rep.get("reentry"):
        lines.append(f"  {rep['reentry']['line']}: the run ended there, after {rep['steps']} steps")
    if "fault_events" in rep:
        lines.append(f"  fault events ({rep['faults']}): {len(rep['fault_events'])}")
        lines += [f"    t = {e['t_s']:9.1f} s  {e['phase']:5s}  {e['spec']}" for e in rep["fault_events"][:20]]
    if "out" in rep:
        lines.append(f"  arrays written to {rep['out']}")
    return "\n".join(lines)


def _cmd(args: argparse.Namespace) -> int:
    rep = run_sim(args.days, args.seed, args.config, args.batch, args.out, args.record_every,
                  show_progress=not args.json, faults=args.faults)
    emit(rep, args.json, summary_text(rep))
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("sim", help="run the default scenario headless and summarize it",
                       description="Closed-loop headless run (plant + sensors + flight logic) of config/magsat.yaml.")
    p.add_argument("--days", type=float, default=1.0, help="simulated days (default 1)")
    p.add_argument("--seed", type=int, default=0, help="sensor-noise seed of the first member (default 0)")
    p.add_argument("--config", default=None, help="parameter file (ROS 2 form); default config/magsat.yaml")
    p.add_argument("--batch", type=int, default=1, help="members, seeds seed .. seed+N-1 (default 1)")
    p.add_argument("--record-every", type=int, default=10, help="keep every N-th control step (default 10)")
    p.add_argument("--out", default=None, help="write the arrays to FILE.npz")
    p.add_argument("--faults", default=None, metavar="FILE",
                   help="fault scenario YAML (docs/FAULTS.md), applied to every member")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_cmd)
