"""`magsat bag info|export|repair|plot`: bag tools (logic in magsat_ros.bag; argparse only here)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .main import emit

__all__ = ["register"]


def _info(args: argparse.Namespace) -> int:
    from ..bag.info import bag_info, format_info

    info = bag_info(args.bag, digest=args.digest or bool(args.digest_exclude), digest_exclude=args.digest_exclude)
    emit(info, args.json, format_info(info))
    return 0


def _export(args: argparse.Namespace) -> int:
    from ..bag.export import export_csv
    from ..bag.reader import BagReader

    if args.foxglove:
        from ..bag.foxglove_views import export_foxglove

        rep = export_foxglove(args.bag, args.output)
        emit(rep, args.json, f"{rep['output']}: the bag's {sum(rep['messages'].values()) - sum(rep['derived'].values())}"
                             " messages and " + ", ".join(f"{k} {v}" for k, v in rep["derived"].items()))
        return 0
    reader = BagReader(args.bag)
    if reader.truncated:
        sys.stderr.write(f"magsat bag: warning: {args.bag} is truncated; exporting its readable part\n")
    topics = [t for chunk in (args.topics or []) for t in chunk.split(",") if t] or None
    out = args.output or str(Path(args.bag).with_name(Path(args.bag).name + "_csv"))
    files = export_csv(reader, topics, out, args.format)
    emit({"files": files}, args.json, "\n".join(files))
    return 0


def _repair(args: argparse.Namespace) -> int:
    from ..bag.repair import repair_bag

    report = repair_bag(args.bag, args.output)
    text = (f"repaired {report['source']} -> {report['output']}: {report['messages']} messages kept"
            + (f", {report['unreadable_tail_bytes']} B unreadable tail dropped" if report["was_truncated"] else
               " (the bag was complete)"))
    emit(report, args.json, text)
    return 0


def _plot(args: argparse.Namespace) -> int:
    from ..bag.plot import plot_bag

    topics = [t for chunk in (args.topics or []) for t in chunk.split(",") if t] or None
    views = [v for chunk in (args.views or []) for v in chunk.split(",") if v] or None
    report = plot_bag(args.bag, args.out, views=views, topics=topics)
    text = "\n".join(f"{f['file']}: {', '.join(s['label'] for s in f['series'])}" for f in report["figures"])
    emit(report, args.json, text)
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("bag", help="inspect, export and repair rosbag2 MCAP bags")
    bsub = p.add_subparsers(dest="bag_command", metavar="BAGCOMMAND", parser_class=type(p))
    bsub.required = True

    pi = bsub.add_parser("info", help="topics, types, counts, rates, duration, loss counters")
    pi.add_argument("bag", help="bag directory or .mcap file")
    pi.add_argument("--json", action="store_true", help="print the report as JSON")
    pi.add_argument("--digest", action="store_true", help="add a SHA-256 of all payloads, in order, per topic")
    pi.add_argument("--digest-exclude", default=None, metavar="REGEX",
                    help="also leave topics matching REGEX out of the digest (implies --digest)")
    pi.set_defaults(func=_info)

    pe = bsub.add_parser("export", help="export topics to CSV (one file per topic)")
    pe.add_argument("bag", help="bag directory or .mcap file")
    pe.add_argument("--topics", nargs="+", default=None, help="topics to export (default: all)")
    pe.add_argument("--format", default="csv", help="output format (csv)")
    pe.add_argument("-o", "--output", default=None,
                    help="output directory (default: BAG_csv); with --foxglove the MCAP file (BAG_foxglove.mcap)")
    pe.add_argument("--foxglove", action="store_true",
                    help="one MCAP file for Foxglove: the bag as recorded plus the derived channels the layout "
                         "shows (docs/FOXGLOVE.md)")
    pe.add_argument("--json", action="store_true", help="print the list of files as JSON")
    pe.set_defaults(func=_export)

    pr = bsub.add_parser("repair", help="rewrite a damaged (killed) bag whole, with index and metadata.yaml")
    pr.add_argument("bag", help="bag directory or .mcap file")
    pr.add_argument("-o", "--output", default=None, help="write the repaired bag here (default: in place)")
    pr.add_argument("--json", action="store_true", help="print the report as JSON")
    pr.set_defaults(func=_repair)

    pp = bsub.add_parser("plot", help="PNG figures of the standard views (attitude, pitch axis, wheel, coils, ...)",
                         description="One PNG per standard view the bag has the topics for, sim time on the x axis, "
                                     "ground commands and fault starts/ends as vertical markers (docs/BAGS.md).")
    pp.add_argument("bag", help="bag directory or .mcap file (graph or flight bag)")
    pp.add_argument("--out", default=None, metavar="DIR", help="output directory (default: BAG_plots)")
    pp.add_argument("--topics", nargs="+", default=None,
                    help="only the views showing these topics; a topic no view shows gets a figure of its fields")
    pp.add_argument("--views", nargs="+", default=None, help="only these views (default: every one the bag allows)")
    pp.add_argument("--json", action="store_true", help="print the figures and the series each one shows as JSON")
    pp.set_defaults(func=_plot)
