"""The mission in the loop (``magsat launch --composed --mission [--record BAG] [--resume BAG]``): checkpoints.

With ``--record BAG`` the composed process saves the whole loop's state into ``BAG/mission_checkpoint.npz``
every ``mission_checkpoint_period_s`` of sim time (one day), replacing the previous one (atomically: temporary
file + rename). A checkpoint is taken in the plant's ``on_advance`` hook at step k: every node has answered
step k - 1 and nothing of step k is out yet, so the state is that of a step boundary. It holds
- the plant's state vector, sensor hold, last actuators, boom command and physics vectors; each sensor node's
  sample-and-hold; the flight logic's state and last command (the noise streams and environment tables are
  functions of the seed and the step, rebuilt on demand);
- the recorder's view: how many messages of each topic the bag held at that instant (the recorder drains every
  queue and closes its chunk first, so they are on disk), its decimation windows and the last /clock;
- the configuration's fingerprint (every parameter and the ground script's text) and the parameters themselves.

``--resume BAG`` (supervisor side, ``prepare_resume``): the checkpoint must exist and match the configuration
(else one line, exit 2, nothing touched); BAG is renamed to ``BAG.interrupted``, a new BAG gets that bag's
first messages up to the checkpoint (per topic, in order: ``copy_prefix``), the nodes take the saved state
(``restore``), the ground console gets the script lines from the checkpoint's time on, and the run goes on.
The part of the interrupted bag after the checkpoint is recomputed bit for bit (lockstep, same seed), so a
resumed run's digest (``magsat bag info --digest``) equals the uninterrupted run's. ``BAG.interrupted`` is
removed once the resumed run has ended cleanly, and kept (with a line naming it) otherwise.
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from ...core.errors import MagsatError
from ...core.schema import run_param_map

__all__ = ["CHECKPOINT_NAME", "fingerprint", "Checkpointer", "load_checkpoint", "prepare_resume", "restore",
           "copy_prefix", "script_from", "INTERRUPTED_SUFFIX"]

CHECKPOINT_NAME = "mission_checkpoint.npz"
INTERRUPTED_SUFFIX = ".interrupted"


def _param_map(params: Any) -> dict[str, str]:
    return run_param_map(params)


def fingerprint(params: Any, script_text: str) -> str:
    """SHA-256 over every parameter of the run (name and value; ``schema.run_param_map``) and the ground
    script's text."""
    h = hashlib.sha256(json.dumps(_param_map(params), sort_keys=True).encode())
    h.update(b"\0script\0" + script_text.encode())
    return h.hexdigest()


# ---------------------------------------------------------------------- node state
def _node_state(name: str, node: Any) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """(JSON-able scalars, arrays) of one node at a step boundary."""
    if name == "plant":
        pl = node.plant
        return ({"k": int(pl.k), "meas_k": int(pl._meas_k), "boom_cmd_m": float(pl.boom_cmd_m)},
                {"x": pl.x, "hold": pl.hold, "last_act": pl.last_act, "pv": pl.pv, "sp": pl.sp, "mats": pl.mats})
    if name == "fsw":
        lg = node.logic
        return ({"last_k": int(node.last_k), "command_count": int(node.command_count),
                 "last_command_step": int(node.last_command_step),
                 "last_command": lg.last_command, "last_verdict": lg.last_verdict},
                {"state": lg.state, "fp": lg.fp})
    return {"last_k": int(node.last_k)}, {"hold": node.hold}


def _restore_node(name: str, node: Any, scal: dict[str, Any], arr: dict[str, np.ndarray]) -> None:
    def put(dst: np.ndarray, key: str) -> None:
        dst[...] = arr[f"{name}.{key}"]          # in place: the fault layer's views share these arrays

    if name == "plant":
        pl = node.plant
        for key in ("x", "hold", "last_act", "pv", "sp", "mats"):
            put(getattr(pl, key), key)
        pl.k = node.k = int(scal["k"])
        pl._meas_k = int(scal["meas_k"])
        pl.boom_cmd_m = float(scal["boom_cmd_m"])
        node.latest_act = pl.last_act.copy()
        node.published_k = node.k - 1            # step k's truth has not gone out: the loop starts with it
        node._schedule_sent = True               # the step-0 events are in the copied part of the bag
        return
    if name == "fsw":
        lg = node.logic
        put(lg.state, "state")
        put(lg.fp, "fp")
        lg.last_command = [None if c is None else tuple(c) for c in scal["last_command"]]
        lg.last_verdict = [None if v is None else tuple(v) for v in scal["last_verdict"]]
        node.last_k = int(scal["last_k"])
        node.command_count = int(scal["command_count"])
        node.last_command_step = int(scal["last_command_step"])
        return
    put(node.hold, "hold")
    node.last_k = int(scal["last_k"])


# ---------------------------------------------------------------------- checkpoints (composed process)
class Checkpointer:
    """The plant's ``on_advance`` hook: a checkpoint into ``bag_dir`` every ``period_steps`` steps."""

    def __init__(self, bag_dir: str | os.PathLike[str], period_steps: int, nodes: dict[str, Any], recorder: Any,
                 meta: dict[str, Any]) -> None:
        self.path = Path(bag_dir) / CHECKPOINT_NAME
        self.period_steps = max(1, int(period_steps))
        self.nodes = nodes
        self.recorder = recorder
        self.meta = dict(meta)
        self.saved = 0

    def on_advance(self, k: int) -> None:
        if k % self.period_steps == 0:
            self.save(k)

    def save(self, k: int) -> None:
        rec = self.recorder
        rec.drain_all()
        rec._release(True)          # every message of steps < k, with the log time it gets anyway
        rec.writer.flush()          # closed chunk, handed to the OS: a later kill cannot take it
        scalars: dict[str, Any] = {}
        arrays: dict[str, np.ndarray] = {}
        for name, node in self.nodes.items():
            sc, ar = _node_state(name, node)
            scalars[name] = sc
            arrays.update({f"{name}.{key}": np.array(v) for key, v in ar.items()})
        meta = dict(self.meta, step=int(k), nodes=scalars,
                    counts={n: int(t.count) for n, t in rec.writer.topics.items()},
                    decimate_window={n: int(w) for n, w in rec.decimate_window.items()},
                    clock_sim_ns=int(rec._clock_sim[-1]) if rec._clock_sim else 0)
        arrays["meta"] = np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8)
        tmp = self.path.with_name(self.path.name + ".tmp")
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.path)
        self.saved += 1


def load_checkpoint(bag_dir: str | os.PathLike[str]) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """(meta, arrays) of BAG's checkpoint; MagsatError (one line) when there is none or it is unreadable."""
    path = Path(bag_dir) / CHECKPOINT_NAME
    if not path.is_file():
        raise MagsatError(f"--resume {bag_dir}: no mission checkpoint in it ({CHECKPOINT_NAME}, written every "
                          "mission_checkpoint_period_s by `magsat launch --composed --mission --record BAG`); "
                          "nothing was changed")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(arrays.pop("meta").tobytes().decode())
    except (OSError, ValueError, KeyError) as exc:
        raise MagsatError(f"--resume {bag_dir}: its checkpoint {CHECKPOINT_NAME} is unreadable ({exc}); "
                          "nothing was changed") from None
    return meta, arrays


def restore(nodes: dict[str, Any], recorder: Any, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
    """The saved state into freshly built nodes (before the loop starts) and the recorder's decimation/clock."""
    for name, node in nodes.items():
        _restore_node(name, node, meta["nodes"][name], arrays)
    if recorder is not None:
        recorder.decimate_window.update({n: int(w) for n, w in meta["decimate_window"].items()})
        # log times before the first new /clock: the last one of the checkpoint (as in the uninterrupted run)
        recorder._clock_recv.append(0)
        recorder._clock_sim.append(int(meta["clock_sim_ns"]))


def copy_prefix(old_bag: str | os.PathLike[str], recorder: Any, counts: dict[str, int]) -> int:
    """The first ``counts[topic]`` messages of each topic of ``old_bag`` into the recorder's new bag, in file
    order with their times; returns how many. MagsatError if the old bag holds fewer than its checkpoint says."""
    import yaml

    from ...bag.reader import BagReader

    reader = BagReader(old_bag)
    writer = recorder.writer
    short = {n: (reader.topics[n].count if n in reader.topics else 0, c) for n, c in counts.items()
             if c and (n not in reader.topics or reader.topics[n].count < c)}
    if short:
        n, (have, want) = next(iter(sorted(short.items())))
        raise MagsatError(f"--resume {old_bag}: topic {n} holds {have} messages, its checkpoint counts {want}; "
                          "the bag is not the one the checkpoint was written with")
    infos = {}
    for n, c in counts.items():
        if c:
            meta = reader.topics[n]
            qos = yaml.safe_load(meta.offered_qos_profiles) if meta.offered_qos_profiles else []
            infos[n] = writer.topics[n] if n in writer.topics else writer.add_topic(
                n, meta.type, qos_profiles=qos or [], type_hash=meta.type_hash,
                definition=(meta.schema_encoding, meta.schema_text))
    left = {n: c for n, c in counts.items() if c}
    copied = 0
    for m in reader.messages(list(left)):
        if left.get(m.topic, 0) <= 0:
            if not any(left.values()):
                break
            continue
        writer.write(infos[m.topic], m.log_time_ns, m.data, m.receive_time_ns, m.sequence)
        left[m.topic] -= 1
        copied += 1
    for n, c in counts.items():
        if c and n in recorder.counters:
            recorder.counters[n].written += c
    return copied


def script_from(text: str, t0_s: float) -> str:
    """The script lines at or after sim time t0_s (the others already acted before the checkpoint)."""
    out = []
    for raw in text.splitlines():
        body = raw.split("#", 1)[0].split()
        if len(body) >= 2 and body[0].lower() == "at":
            try:
                if float(body[1]) < t0_s:
                    continue
            except ValueError:
                pass
        out.append(raw)
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------------- supervisor side
def prepare_resume(bag: str, params: Any, script_text: str) -> dict[str, Any]:
    """Check that BAG can be resumed with this configuration (one-line MagsatError otherwise, BAG untouched);
    returns the checkpoint's meta."""
    p = Path(bag)
    if not p.is_dir():
        raise MagsatError(f"--resume {bag}: no such bag directory")
    old = Path(str(p) + INTERRUPTED_SUFFIX)
    if old.exists():
        raise MagsatError(f"--resume {bag}: {old} exists (an earlier resume's interrupted recording); move it "
                          "away first")
    meta, _arrays = load_checkpoint(p)
    if meta.get("fingerprint") != fingerprint(params, script_text):
        mine, theirs = _param_map(params), dict(meta.get("params", {}))
        diff = sorted(k for k in set(mine) | set(theirs) if mine.get(k) != theirs.get(k))
        what = (f"parameter(s) {', '.join(diff[:4])}{' ...' if len(diff) > 4 else ''} differ (bag: "
                f"{theirs.get(diff[0], 'absent')}, now: {mine.get(diff[0], 'absent')})" if diff
                else "the ground script differs")
        raise MagsatError(f"--resume {bag}: recorded with another configuration: {what}; resume it with the "
                          "configuration and script it was recorded with; nothing was changed")
    try:
        from ...bag.reader import BagReader

        BagReader(p)
    except Exception as exc:  # noqa: BLE001 - any unreadable bag: one line
        raise MagsatError(f"--resume {bag}: the bag is unreadable ({exc}); nothing was changed") from None
    return meta
