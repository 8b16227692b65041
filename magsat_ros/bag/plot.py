"""``magsat bag plot``: PNG figures of the standard views of any bag the project writes (graph or flight).

Each view names the topics it reads; a view is drawn when the bag has at least one of them (a graph bag and a
flight bag carry different topics for the same quantity, e.g. the boom length). Every figure has sim time (the
recorded log time, s) on its x axis and the ground commands (``/magsat/ground/*``) and fault starts and ends
(``/magsat/events``, phases ``start`` / ``end``) as vertical markers. Views (series, units in the label):

| view | series | topics |
|---|---|---|
| ``attitude`` | roll, pitch, yaw of B in O (seed 3-1-2), deg | /magsat/truth/euler_BO |
| ``pitch_axis`` | right ascension, declination of +y_B minus NON's, deg | /magsat/truth/odom |
| ``definitive_attitude`` | q_BN x, y, z, w | /magsat/attitude/definitive |
| ``sensors`` | IR roll, IR pitch, deg; pitch-gyro rate, deg/s | /magsat/sensors/ir, /magsat/sensors/gyro |
| ``wheel`` | wheel speed, rpm (and the dump band about the nominal speed, when the fsw status reports it) | /magsat/sensors/wheel_tach, /magsat/fsw/status |
| ``coils`` | commanded coil dipole x, y, z, A m^2 | /magsat/cmd/coil_dipole |
| ``boom`` | trim-boom length, m | /magsat/truth/joints, /magsat/trim_boom |
| ``environment`` | density, kg/m^3; altitude above the equatorial radius, km | /magsat/environment/density, /magsat/truth/odom |
| ``torque`` | external torque x, y, z, N m | /magsat/truth/external_torque |

``--topics T ...`` keeps the views that show any of the named topics; a named topic that no view shows gets a
figure of its own numeric fields (``topic_<name>``). Figures are drawn with matplotlib's Agg backend on
``matplotlib.figure.Figure`` objects (no pyplot state), one PNG per view.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

from .errors import BagError
from .reader import BagReader

__all__ = ["VIEWS", "Panel", "Series", "Marker", "views_for", "build_views", "draw", "plot_bag", "PlotError"]

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
GROUND_PREFIX = "/magsat/ground/"
EVENTS = "/magsat/events"
FSW_STATUS = "/magsat/fsw/status"
T = {"euler": "/magsat/truth/euler_BO", "odom": "/magsat/truth/odom", "joints": "/magsat/truth/joints",
     "definitive": "/magsat/attitude/definitive", "ir": "/magsat/sensors/ir", "gyro": "/magsat/sensors/gyro",
     "tach": "/magsat/sensors/wheel_tach", "coil": "/magsat/cmd/coil_dipole", "trim_boom": "/magsat/trim_boom",
     "density": "/magsat/environment/density", "torque": "/magsat/truth/external_torque"}
#: ground command topic -> (operator name, SI -> operator factor; None for a non-numeric command)
GROUND_NAMES = {"boom_length": ("boom", 1.0), "pitch_bias": ("pitch_bias_deg", 180.0 / math.pi),
                "rollyaw_error_bound": ("rollyaw_bound_deg", 180.0 / math.pi),
                "dump_band": ("dump_band_rpm", RPM_PER_RAD_S), "coils_enabled": ("coils", None),
                "fsw_mode": ("mode", None)}


class PlotError(BagError, ValueError):
    """A plot request the bag cannot satisfy (no topic of a view, an unknown view)."""


@dataclass
class Series:
    label: str
    topic: str
    field: str
    t_s: np.ndarray
    y: np.ndarray
    style: str = "-"


@dataclass
class Panel:
    ylabel: str
    series: list[Series] = field(default_factory=list)
    log_y: bool = False


@dataclass
class Marker:
    t_s: float
    label: str
    kind: str          # "command" | "fault"


@dataclass
class View:
    name: str
    title: str
    topics: tuple[str, ...]
    make: Callable[[dict[str, dict[str, np.ndarray]], Any], list[Panel]]


def _col(d: dict[str, np.ndarray], key: str, j: int | None = None) -> np.ndarray:
    a = np.asarray(d[key])
    if j is not None:
        if a.dtype == object:
            return np.array([float(v[j]) if len(v) > j else math.nan for v in a], dtype=float)
        return a[:, j].astype(float) if a.ndim == 2 else np.full(len(a), math.nan)
    return a.astype(float)


def _s(data: dict[str, dict[str, np.ndarray]], topic: str, key: str, label: str, scale: float = 1.0,
       j: int | None = None) -> Series:
    d = data[topic]
    return Series(label, topic, key if j is None else f"{key}[{j}]", d["t_s"], _col(d, key, j) * scale)


def _attitude(data: dict[str, dict[str, np.ndarray]], _p: Any) -> list[Panel]:
    e, k = T["euler"], 180.0 / math.pi
    return [Panel("roll phi (deg)", [_s(data, e, "vector.x", "roll", k)]),
            Panel("pitch theta (deg)", [_s(data, e, "vector.y", "pitch", k)]),
            Panel("yaw psi (deg)", [_s(data, e, "vector.z", "yaw", k)])]


def odom_arrays(d: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q_BN (n, 4) scalar last, r_N (n, 3) m, v_N (n, 3) m/s) of a loaded /magsat/truth/odom."""
    q = np.stack([d[f"pose.pose.orientation.{c}"] for c in "xyzw"], axis=1).astype(float)
    r = np.stack([d[f"pose.pose.position.{c}"] for c in "xyz"], axis=1).astype(float)
    v = np.stack([d[f"twist.twist.linear.{c}"] for c in "xyz"], axis=1).astype(float)
    return q, r, v


def _pitch_axis(data: dict[str, dict[str, np.ndarray]], _p: Any) -> list[Panel]:
    from ..core.derived import attitude_arrays

    d = data[T["odom"]]
    ch = attitude_arrays(*odom_arrays(d))
    o = T["odom"]
    return [Panel("RA(+y_B) - RA(NON) (deg)", [Series("right ascension", o, "ra_deg", d["t_s"], ch["ra_deg"])]),
            Panel("Dec(+y_B) - Dec(NON) (deg)", [Series("declination", o, "dec_deg", d["t_s"], ch["dec_deg"])])]


def _definitive(data: dict[str, dict[str, np.ndarray]], _p: Any) -> list[Panel]:
    q = T["definitive"]
    return [Panel("q_BN", [_s(data, q, f"quaternion.{c}", c) for c in "xyzw"])]


def _sensors(data: dict[str, dict[str, np.ndarray]], _p: Any) -> list[Panel]:
    k = 180.0 / math.pi
    out = []
    if T["ir"] in data:
        out.append(Panel("IR scanner (deg)", [_s(data, T["ir"], "vector.x", "roll", k),
                                              _s(data, T["ir"], "vector.y", "pitch", k)]))
    if T["gyro"] in data:
        out.append(Panel("pitch gyro (deg/s)", [_s(data, T["gyro"], "angular_velocity.y", "rate y", k)]))
    return out


def _status_series(d: dict[str, np.ndarray], key: str) -> tuple[np.ndarray, np.ndarray]:
    """(t_s, value) of a numeric key of the first status of each DiagnosticArray message (missing: NaN)."""
    vals = []
    for sts in d["status"]:
        v = math.nan
        if len(sts):
            for kv in sts[0].values:
                if kv.key == key:
                    try:
                        v = float(kv.value)
                    except ValueError:
                        pass
                    break
        vals.append(v)
    return np.asarray(d["t_s"]), np.asarray(vals, dtype=float)


def _wheel(data: dict[str, dict[str, np.ndarray]], params: Any) -> list[Panel]:
    p = Panel("wheel speed (rpm)")
    if T["tach"] in data:
        p.series.append(_s(data, T["tach"], "velocity", "wheel speed", RPM_PER_RAD_S, 0))
    if FSW_STATUS in data and len(data[FSW_STATUS]["t_s"]):
        t, band = _status_series(data[FSW_STATUS], "dump_band_rpm")
        if np.isfinite(band).any():     # the band about the nominal wheel speed (flight_logic.py)
            nominal = float(params["wheel_speed_nominal_rpm"])
            p.series.append(Series("dump band high", FSW_STATUS, "nominal + dump_band_rpm", t, nominal + band, "--"))
            p.series.append(Series("dump band low", FSW_STATUS, "nominal - dump_band_rpm", t, nominal - band, "--"))
    return [p]


def _coils(data: dict[str, dict[str, np.ndarray]], _p: Any) -> list[Panel]:
    c = T["coil"]
    return [Panel("coil dipole (A m^2)", [_s(data, c, f"vector.{a}", a) for a in "xyz"])]


def _boom(data: dict[str, dict[str, np.ndarray]], _p: Any) -> list[Panel]:
    p = Panel("trim boom length (m)")
    if T["joints"] in data:
        p.series.append(_s(data, T["joints"], "position", "boom (truth)", 1.0, 1))
    if T["trim_boom"] in data:
        p.series.append(_s(data, T["trim_boom"], "position", "boom", 1.0, 0))
    return [p]


def _environment(data: dict[str, dict[str, np.ndarray]], params: Any) -> list[Panel]:
    out = []
    if T["density"] in data:
        out.append(Panel("density (kg/m^3)", [_s(data, T["density"], "data", "density")], log_y=True))
    if T["odom"] in data:
        d = data[T["odom"]]
        _q, r, _v = odom_arrays(d)
        alt = np.linalg.norm(r, axis=1) / 1e3 - float(params["earth_radius_km"])
        out.append(Panel("altitude (km)", [Series("altitude", T["odom"], "|pose.pose.position| - R_E",
                                                  d["t_s"], alt)]))
    return out


def _torque(data: dict[str, dict[str, np.ndarray]], _p: Any) -> list[Panel]:
    w = T["torque"]
    return [Panel("external torque (N m)", [_s(data, w, f"wrench.torque.{a}", a) for a in "xyz"])]


VIEWS: dict[str, View] = {v.name: v for v in (
    View("attitude", "attitude of B in O (seed 3-1-2)", (T["euler"],), _attitude),
    View("pitch_axis", "pitch axis relative to the negative orbit normal", (T["odom"],), _pitch_axis),
    View("definitive_attitude", "definitive attitude", (T["definitive"],), _definitive),
    View("sensors", "flight-logic sensors", (T["ir"], T["gyro"]), _sensors),
    View("wheel", "reaction wheel", (T["tach"], FSW_STATUS), _wheel),
    View("coils", "magnetic coils", (T["coil"],), _coils),
    View("boom", "trim boom", (T["joints"], T["trim_boom"]), _boom),
    View("environment", "environment", (T["density"], T["odom"]), _environment),
    View("torque", "external torque", (T["torque"],), _torque),
)}
#: the topic a view cannot do without (the others only add to it)
_PRIMARY = {"wheel": (T["tach"],), "environment": (T["density"], T["odom"])}


def _drawable(view: View, topics: Iterable[str]) -> bool:
    have = set(topics)
    return any(t in have for t in _PRIMARY.get(view.name, view.topics))


def views_for(reader: BagReader, views: list[str] | None = None,
              topics: list[str] | None = None) -> tuple[list[View], list[str]]:
    """The views to draw and the topics (named in ``topics``) that no view shows. Raises PlotError / UnknownTopicError."""
    reader.check_topics(topics)
    if views:
        for v in views:
            if v not in VIEWS:
                raise PlotError(f"view {v!r} is unknown; views: {', '.join(VIEWS)}")
            if not _drawable(VIEWS[v], reader.topics):
                raise PlotError(f"view {v!r} needs one of {', '.join(_PRIMARY.get(v, VIEWS[v].topics))}; "
                                f"{reader.path} has none of them")
        chosen = [VIEWS[v] for v in views]
    else:
        chosen = [v for v in VIEWS.values() if _drawable(v, reader.topics)]
    extra: list[str] = []
    if topics:
        chosen = [v for v in chosen if set(v.topics) & set(topics)]
        shown = {t for v in chosen for t in v.topics}
        extra = [t for t in topics if t not in shown]
    if not chosen and not extra:
        need = "; ".join(f"{v.name}: {' or '.join(_PRIMARY.get(v.name, v.topics))}" for v in VIEWS.values())
        raise PlotError(f"{reader.path} has none of the topics the standard views need ({need})")
    return chosen, extra


def markers(data: dict[str, dict[str, np.ndarray]]) -> list[Marker]:
    """Ground commands and fault starts/ends, in time order."""
    out: list[Marker] = []
    for topic, d in data.items():
        if not topic.startswith(GROUND_PREFIX):
            continue
        name, k = GROUND_NAMES.get(topic[len(GROUND_PREFIX):], (topic[len(GROUND_PREFIX):], None))
        for t, v in zip(d["t_s"], d["data"]):
            text = f"{float(v) * k:g}" if k is not None else (("on" if v else "off") if isinstance(v, (bool, np.bool_))
                                                              else str(v))
            out.append(Marker(float(t), f"{name} {text}", "command"))
    if EVENTS in data:
        d = data[EVENTS]
        for t, sts in zip(d["t_s"], d["status"]):
            for st in sts:
                kv = {x.key: x.value for x in st.values}
                if kv.get("phase") in ("start", "end"):
                    try:
                        ts = float(kv.get("t_s", t))
                    except ValueError:
                        ts = float(t)
                    out.append(Marker(ts, f"{kv.get('fault', st.name)} {kv['phase']}", "fault"))
    return sorted(out, key=lambda m: m.t_s)


_SKIP_FIELDS = ("log_time_ns", "receive_time_ns", "sequence", "t_s", "header.stamp.sec", "header.stamp.nanosec")


def _topic_panels(data: dict[str, dict[str, np.ndarray]], topic: str) -> list[Panel]:
    d = data[topic]
    p = Panel(topic)
    for key, a in d.items():
        if key in _SKIP_FIELDS or not isinstance(a, np.ndarray) or a.ndim != 1 or a.dtype.kind not in "fiub":
            continue
        p.series.append(Series(key, topic, key, d["t_s"], a.astype(float)))
    if not p.series:
        raise PlotError(f"topic {topic} has no numeric scalar field to plot")
    return [p]


def build_views(reader: BagReader, views: list[str] | None = None, topics: list[str] | None = None,
                params: Any = None) -> tuple[list[tuple[str, str, list[Panel]]], list[Marker]]:
    """[(figure name, title, panels)] and the markers, from the bag's data through ``load_bag``."""
    from .load import load_bag

    chosen, extra = views_for(reader, views, topics)
    wanted = {t for v in chosen for t in v.topics} | set(extra) | {EVENTS}
    wanted |= {t for t in reader.topics if t.startswith(GROUND_PREFIX)}
    data = load_bag(reader, sorted(t for t in wanted if t in reader.topics))
    if params is None and any(v.name in ("environment", "wheel") for v in chosen):
        from ..core.params import load_params
        params = load_params()
    figs = [(v.name, v.title, v.make(data, params)) for v in chosen]
    figs += [(f"topic_{t.strip('/').replace('/', '_')}", t, _topic_panels(data, t)) for t in extra]
    return figs, markers(data)


def draw(title: str, panels: list[Panel], marks: list[Marker]) -> Any:
    """A matplotlib Figure (Agg canvas) of the panels over sim time, with the markers as vertical lines."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 2.2 + 2.0 * len(panels)))
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    for ax, p in zip(axes, panels):
        for s in p.series:
            ax.plot(s.t_s, s.y, s.style, label=s.label, linewidth=0.8)
        if p.log_y and any(np.nanmin(s.y, initial=np.inf) > 0 for s in p.series):
            ax.set_yscale("log")
        ax.set_ylabel(p.ylabel)
        ax.grid(True, alpha=0.3)
        for m in marks:
            ax.axvline(m.t_s, color="tab:red" if m.kind == "fault" else "tab:gray", linestyle=":", linewidth=0.8,
                       gid=f"marker:{m.kind}")
        if len(p.series) > 1:
            ax.legend(loc="upper right", fontsize=8)
    top = axes[0]
    at: dict[float, list[Marker]] = {}
    for m in marks:                      # markers at the same time share one label
        at.setdefault(m.t_s, []).append(m)
    for t, ms in at.items():
        top.annotate(", ".join(m.label for m in ms), (t, 1.0), xycoords=("data", "axes fraction"), rotation=90,
                     fontsize=7, va="bottom", ha="center",
                     color="tab:red" if any(m.kind == "fault" for m in ms) else "dimgray")
    axes[-1].set_xlabel("sim time (s)")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_bag(path: str | os.PathLike[str], out_dir: str | os.PathLike[str] | None = None,
             views: list[str] | None = None, topics: list[str] | None = None) -> dict[str, Any]:
    """Write one PNG per view into ``out_dir`` (default BAG_plots); returns the report (figures and series)."""
    reader = BagReader(path)
    figs, marks = build_views(reader, views, topics)
    out = Path(out_dir) if out_dir is not None else Path(str(Path(path)) + "_plots")
    if out.exists() and not out.is_dir():
        raise PlotError(f"--out {out} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    report: dict[str, Any] = {"bag": str(path), "out": str(out), "truncated": reader.truncated, "figures": [],
                              "markers": [{"t_s": m.t_s, "label": m.label, "kind": m.kind} for m in marks]}
    for name, title, panels in figs:
        fig = draw(title, panels, marks)
        file = out / f"{name}.png"
        fig.savefig(file, dpi=100)
        report["figures"].append({
            "name": name, "title": title, "file": str(file),
            "series": [{"label": s.label, "topic": s.topic, "field": s.field, "points": int(len(s.t_s)),
                        "panel": p.ylabel} for p in panels for s in p.series]})
    return report
