"""`magsat campaign` logic (argparse stays in cli/cmd_campaign.py): run or rerun, write, summarize."""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..core.progress import Progress
from .figures import make_figures
from .results import read_results, write_results
from .run import BatchOutput, CampaignRun, rerun_member, run_campaign
from .sampling import member_draw
from .spec import load_spec
from .summary import render_table, summary_stats

__all__ = ["campaign_command", "compare_outputs", "results_path", "CampaignReport", "MemberRerunReport"]


@dataclass
class CampaignReport:
    """What ``magsat campaign SPEC`` reports (``to_dict`` is its --json): the run, its speed, the results file
    and figures, the dispersion check and the summary statistics of every metric."""

    campaign: str
    seed: int
    members: int
    batch_size: int
    batches: int
    days: float
    scheduler: str
    wall_s: float
    members_per_s: float
    member_days_per_wall_s: float
    results: str                                  # the Parquet results file
    figures: dict[str, str]                       # figure name -> PNG file
    dispersions_verified: dict[str, Any]          # per dispersed key: range drawn, distinct values, probe check
    summary: dict[str, Any]                       # per metric: n, mean, std, min, max, percentiles

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class MemberRerunReport:
    """What ``magsat campaign SPEC --rerun K`` reports: member K run alone and compared with the stored one."""

    campaign: str
    member: int
    sim_seed: int
    inputs: dict[str, float]                      # the member's drawn dispersion values
    wall_s: float
    rerun_results: str                            # the rerun's own results file
    compared_with: str | None                     # the campaign's results file, if there was one
    bit_identical: bool | None                    # None: nothing to compare with
    differs: list[str] | None = None              # the series that differ

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        if self.compared_with is None:
            out.pop("differs")
        return out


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


def _batch_progress(prog: Progress) -> Callable[[int, int], None]:
    def show(done: int, total: int) -> None:
        prog.update(done=float(done), text=f"batch {done}/{total}", total=float(total))
    return show


def campaign_command(spec_path: str, scheduler: str | None = None, out_dir: str | None = None,
                     rerun: int | None = None, quiet: bool = False
                     ) -> tuple[CampaignReport | MemberRerunReport, str, int]:
    """Run the campaign (or rerun one member); return (report, text, exit status)."""
    spec = load_spec(spec_path)
    out = Path(out_dir) if out_dir else Path(f"campaign_{spec.name}")
    res_file = results_path(out, spec.name)
    if rerun is not None:
        return _rerun(spec, rerun, out, res_file)
    with Progress("magsat campaign", total=1.0, enabled=not quiet) as prog:
        run = run_campaign(spec, scheduler=scheduler, progress=_batch_progress(prog))
    write_results(run, res_file)
    figures = make_figures(run.output, out, spec.name)
    stats = summary_stats(run.output)
    report = CampaignReport(campaign=spec.name, seed=spec.seed, members=spec.members, batch_size=spec.batch_size,
                            batches=run.n_batches, days=spec.days, scheduler=run.scheduler, wall_s=run.wall_s,
                            members_per_s=spec.members / run.wall_s,
                            member_days_per_wall_s=spec.members * spec.days / run.wall_s,
                            results=str(res_file), figures={k: str(out / v) for k, v in figures.items()},
                            dispersions_verified=run.verification, summary=stats)
    title = (f"campaign {spec.name}: {spec.members} members x {spec.days:g} days, seed {spec.seed}, "
             f"{run.scheduler}, {run.wall_s:.1f} s")
    text = render_table(stats, title) + f"results: {res_file}\nfigures: " + \
        ", ".join(str(out / v) for v in figures.values())
    return report, text, 0


def _rerun(spec: Any, member: int, out: Path, res_file: Path) -> tuple[MemberRerunReport, str, int]:
    draw = member_draw(spec, member)
    t0 = time.perf_counter()
    alone = rerun_member(spec, member)
    wall = time.perf_counter() - t0
    mine = out / f"{spec.name}_member_{member}.parquet"
    write_results(CampaignRun(spec=spec, output=alone, verification={}, scheduler="local (rerun)", wall_s=wall,
                              n_batches=1), mine)
    report = MemberRerunReport(campaign=spec.name, member=member, sim_seed=draw.sim_seed, inputs=draw.inputs,
                               wall_s=wall, rerun_results=str(mine), compared_with=None, bit_identical=None)
    if res_file.is_file():
        stored = read_results(res_file).member(member)
        diff = compare_outputs(alone, stored)
        report.compared_with, report.bit_identical, report.differs = str(res_file), not diff, diff
        verdict = ("bit-identical to " if not diff else "DIFFERS from ") + f"{res_file}" + \
            ("" if not diff else f" in {', '.join(diff)}")
        status = 0 if not diff else 1
    else:
        verdict = f"no campaign results at {res_file} to compare with"
        status = 0
    inputs = ", ".join(f"{k}={v:.6g}" for k, v in draw.inputs.items())
    text = f"member {member} (sim seed {draw.sim_seed}; {inputs}) rerun in {wall:.1f} s: {verdict}\n" \
           f"written: {mine}"
    return report, text, status
