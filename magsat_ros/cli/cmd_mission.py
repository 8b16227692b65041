"""`magsat mission report BAG [--out DIR] [--config FILE] [--json]`: the mission in the loop, from its bag.

The equilibrium pitch history from the loop's own data against Eq. 23 (cf. the seed's Fig. 6), the pitch-axis
drift, the wheel speed and momentum dumps, altitude and density, the ground commands as markers, and the
singularity's date as the loop sees it next to the seed's May 7-21, 1980 (paper/mission_report.py).
"""
from __future__ import annotations

import argparse
from pathlib import Path

from ..core.errors import MagsatError
from .main import emit

__all__ = ["register", "run_report"]


def _config_for(bag: str, config: str | None) -> tuple[object, str]:
    """The parameters: --config, else config/mission.yaml; checked against the bag's checkpoint if it has one."""
    from ..core.params import default_config_path, load_params

    path = config or str(Path(default_config_path()).parent / "mission.yaml")
    params = load_params(path)
    ck = Path(bag) / "mission_checkpoint.npz"
    if ck.is_file():
        import json

        import numpy as np

        with np.load(ck, allow_pickle=False) as z:
            saved = json.loads(z["meta"].tobytes().decode()).get("params", {})
        from ..core.schema import run_param_map

        mine, saved = run_param_map(params), {k: v for k, v in saved.items() if k in run_param_map(params)}
        diff = sorted(k for k in set(mine) | set(saved) if mine.get(k) != saved.get(k))
        if diff:
            raise MagsatError(f"{bag} was recorded with another configuration than {path} ({', '.join(diff[:4])} "
                              "differ); pass the one it was recorded with as --config FILE")
    return params, path


def run_report(args: argparse.Namespace) -> int:
    from ..paper.mission_report import mission_report

    if not Path(args.bag).is_dir():
        raise MagsatError(f"{args.bag}: no such bag directory")
    if args.out and Path(args.out).exists() and not Path(args.out).is_dir():
        raise MagsatError(f"--out {args.out}: exists and is not a directory")
    params, path = _config_for(args.bag, args.config)
    rep = mission_report(args.bag, params, args.out)
    rep["config"] = path
    s = rep["singularity"]
    text = (f"mission report: {rep['bag']} ({rep['span_days'][0]:.2f} to {rep['span_days'][1]:.2f} d, last "
            f"{rep['last_date']}; {rep['days_analysed']} days analysed)\n"
            f"  singularity: loop {s['loop_date'] or 'not within the recorded span'}; Eq. 23 pole "
            f"{s['eq23_date'] or 'not within the span'}; seed {s['seed']}\n"
            f"  mean altitude {rep['altitude_km']['first_day_mean']:.1f} km (first day) -> "
            f"{rep['altitude_km']['last_day_mean']:.1f} km (last day); "
            f"momentum dumps {rep['momentum_dumps']}; ground commands {len(rep['commands'])}; rebuilt vs recorded "
            f"density, max rel. diff {rep['density_rebuilt_max_rel_diff']}\n"
            + "".join(f"  figure: {p}\n" for p in rep.get("figures", [])))
    emit(rep, args.json, text.rstrip())
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("mission", help="the mission in the loop: report on its bag")
    msub = p.add_subparsers(dest="mission_command", metavar="SUBCOMMAND", parser_class=type(p))
    r = msub.add_parser("report", help="equilibrium pitch vs Eq. 23, drift, wheel, altitude, density, commands")
    r.add_argument("bag", help="the bag of `magsat launch --composed --mission --record BAG`")
    r.add_argument("--out", default=None, metavar="DIR", help="write the figures (PNG) into DIR")
    r.add_argument("--config", default=None, metavar="FILE",
                   help="the configuration it was recorded with (default config/mission.yaml)")
    r.add_argument("--json", action="store_true", help="print the report as JSON")
    r.set_defaults(func=run_report)
