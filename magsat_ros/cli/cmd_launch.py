"""`magsat launch [--days D] [--lockstep | --rate RTF] [--record BAG] [--config FILE] [--script FILE] [--faults FILE]
[--restart] [--composed] [--mission] [--resume BAG]
[--foxglove [PORT]] [--foxglove-host HOST] [--foxglove-commands]`."""
from __future__ import annotations

import argparse

from ..core.errors import MagsatError
from .main import emit

__all__ = ["register", "run"]


def run(args: argparse.Namespace) -> int:
    from ..ros.supervisor.composed import launch
    from ..ros.supervisor.supervisor import LaunchOptions

    days = args.days if args.days is not None else (None if args.mission else 1.0)
    opt = LaunchOptions(days=days, lockstep=args.rate is None, rate=args.rate or 1.0, record=args.record,  # type: ignore[arg-type]
                        config=args.config, domain=args.domain, script=args.script, progress=not args.json,
                        faults=args.faults, restart=args.restart, composed=args.composed,
                        mission=args.mission, resume=args.resume, foxglove=args.foxglove,
                        foxglove_host=args.foxglove_host, foxglove_commands=args.foxglove_commands)
    if (args.mission or args.resume) and not args.composed:
        raise MagsatError("--mission/--resume: the mission runs in composed mode (magsat launch --composed --mission)")
    res = launch(opt)
    if args.json:
        emit(res.as_dict(), True)
    return res.code


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("launch", help="run the ROS 2 graph (plant, ir_scanner, gyro, fsw; recorder, ground)",
                       description="Start every node as its own process on its own ROS domain (localhost "
                                   "discovery), show progress, stop cleanly at the end or on Ctrl-C, exit "
                                   "non-zero naming a node that dies.")
    p.add_argument("--days", type=float, default=None,
                   help="simulated days (default 1; with --mission: until the reentry, or the mission's first D days)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--lockstep", action="store_true", help="deterministic lockstep clock (default)")
    mode.add_argument("--rate", type=float, default=None, metavar="RTF",
                      help="free-running at RTF x real time (1 for an operator at the console)")
    p.add_argument("--record", default=None, metavar="BAG", help="record every topic to this bag directory")
    p.add_argument("--config", default=None, metavar="FILE", help="parameter file (default config/magsat.yaml)")
    p.add_argument("--script", default=None, metavar="FILE",
                   help="ground command script ('at <sim time s> <command>' lines) run by the ground console")
    p.add_argument("--faults", default=None, metavar="FILE",
                   help="fault scenario YAML (docs/FAULTS.md); starts/ends published on /magsat/events")
    p.add_argument("--domain", type=int, default=None, help="ROS_DOMAIN_ID, 0-101 or 215-232 (default $ROS_DOMAIN_ID, else one derived from the pid)")
    p.add_argument("--restart", action="store_true",
                   help="respawn a dead ir_scanner, gyro or fsw from its last published state and go on (at most "
                        "restart_max_per_node times each) instead of stopping; the plant and the recorder are not "
                        "restarted (docs/ROBUSTNESS.md)")
    p.add_argument("--composed", action="store_true",
                   help="plant, ir_scanner, gyro, fsw and the recorder as separate nodes in ONE process (same "
                        "topics, types and QoS; faster; no fault isolation, so --restart and node_restart faults "
                        "are refused)")
    p.add_argument("--mission", action="store_true",
                   help="with --composed: the whole mission, launch to reentry (config/mission.yaml and the ground "
                        "script config/mission_commands.txt unless --config/--script), checkpointed into the bag "
                        "every mission_checkpoint_period_s (docs/ROS_INTERFACE.md#the-mission-in-the-loop)")
    p.add_argument("--resume", default=None, metavar="BAG",
                   help="with --composed --mission: go on from BAG's last checkpoint (same config and script)")
    p.add_argument("--foxglove", type=int, nargs="?", const=0, default=None, metavar="PORT",
                   help="serve the graph to Foxglove on ws://HOST:PORT (default port foxglove_port, 8765; "
                        "docs/FOXGLOVE.md)")
    p.add_argument("--foxglove-host", default=None, metavar="HOST",
                   help="address the Foxglove server binds (default foxglove_host, 127.0.0.1)")
    p.add_argument("--foxglove-commands", action="store_true",
                   help="accept ground commands published from Foxglove (checked as the console's)")
    p.add_argument("--json", action="store_true", help="print the run's summary as JSON")
    p.set_defaults(func=run)
