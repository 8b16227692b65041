"""`magsat campaign` logic (argparse stays in cli/cmd_campaign.py): run or rerun, write, summarize."""
from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .figures import make_figures
from .results import read_results, write_results
from .run import BatchOutput, CampaignRun, rerun_member, run_campaign
from .sampling import member_draw
from .spec import load_spec
from .summary import render_table, summary_stats

__all__ = ["campaign_command", "compare_outputs", "results_path"]


def results_path(out_dir: Path, name: str) -> Path:
    return out_dir / f"{name}.parquet"


def compare_outputs(a: BatchOutput, b: BatchOutput) -> list[str]:
    """Names of the arrays that differ (bitwise, NaN == NaN, dtype included); [] when identical."""
    bad = []
    pairs: list[tuple[str, Any, Any]] = [("member", a.member, b.member), ("sim_seed", a.sim_seed, b.sim_seed),
                                         ("t_s", a.t_s, b.t_s)]
    for group in ("inputs", "metrics", "series"):
        ga, gb = getattr(a, group), getattr(b, group)
        if set(ga) != set(gb):
            bad.append(f"{group}: keys {sorted(set(ga) ^ set(gb))}")
        pairs += [(f"{group}.{k}", ga[k], gb[k]) for k in sorted(set(ga) & set(gb))]
    for name, x, y in pairs:
        x, y = np.asarray(x), np.asarray(y)
        same = x.shape == y.shape and x.dtype == y.dtype and (
            np.array_equal(x, y, equal_nan=True) if x.dtype.kind == "f" else np.array_equal(x, y))
        if not same:
            bad.append(name)
    return bad


def _stderr_progress(quiet: bool) -> Callable[[int, int], None] | None:
    if quiet:
        return None
    t0 = time.perf_counter()

    def show(done: int, total: int) -> None:
        sys.stderr.write(f"\rcampaign: batch {done}/{total} done ({time.perf_counter() - t0:.1f} s)")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()
    return show


def campaign_command(spec_path: str, scheduler: str | None = None, out_dir: str | None = None,
                     rerun: int | None = None, quiet: bool = False) -> tuple[dict[str, Any], str, int]:
    """Run the campaign (or rerun one member); return (report, text, exit status)."""
    spec = load_spec(spec_path)
    out = Path(out_dir) if out_dir else Path(f"campaign_{spec.name}")
    res_file = results_path(out, spec.name)
    if rerun is not None:
        return _rerun(spec, rerun, out, res_file)
    run = run_campaign(spec, scheduler=scheduler, progress=_stderr_progress(quiet))
    write_results(run, res_file)
    figures = make_figures(run.output, out, spec.name)
    stats = summary_stats(run.output)
    report = {"campaign": spec.name, "seed": spec.seed, "members": spec.members, "batch_size": spec.batch_size,
              "batches": run.n_batches, "days": spec.days, "scheduler": run.scheduler,
              "wall_s": run.wall_s, "members_per_s": spec.members / run.wall_s,
              "member_days_per_wall_s": spec.members * spec.days / run.wall_s,
              "results": str(res_file), "figures": {k: str(out / v) for k, v in figures.items()},
              "dispersions_verified": run.verification, "summary": stats}
    title = (f"campaign {spec.name}: {spec.members} members x {spec.days:g} days, seed {spec.seed}, "
             f"{run.scheduler}, {run.wall_s:.1f} s")
    text = render_table(stats, title) + f"results: {res_file}\nfigures: " + \
        ", ".join(str(out / v) for v in figures.values())
    return report, text, 0


def _rerun(spec: Any, member: int, out: Path, res_file: Path) -> tuple[dict[str, Any], str, int]:
    draw = member_draw(spec, member)
    t0 = time.perf_counter()
    alone = rerun_member(spec, member)
    wall = time.perf_counter() - t0
    mine = out / f"{spec.name}_member_{member}.parquet"
    write_results(CampaignRun(spec=spec, output=alone, verification={}, scheduler="local (rerun)", wall_s=wall,
                              n_batches=1), mine)
    report: dict[str, Any] = {"campaign": spec.name, "member": member, "sim_seed": draw.sim_seed,
                              "inputs": draw.inputs, "wall_s": wall, "rerun_results": str(mine)}
    if res_file.is_file():
        stored = read_results(res_file).member(member)
        diff = compare_outputs(alone, stored)
        report.update({"compared_with": str(res_file), "bit_identical": not diff, "differs": diff})
        verdict = ("bit-identical to " if not diff else "DIFFERS from ") + f"{res_file}" + \
            ("" if not diff else f" in {', '.join(diff)}")
        status = 0 if not diff else 1
    else:
        report.update({"compared_with": None, "bit_identical": None})
        verdict = f"no campaign results at {res_file} to compare with"
        status = 0
    inputs = ", ".join(f"{k}={v:.6g}" for k, v in draw.inputs.items())
    text = f"member {member} (sim seed {draw.sim_seed}; {inputs}) rerun in {wall:.1f} s: {verdict}\n" \
           f"written: {mine}"
    return report, text, status
