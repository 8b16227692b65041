"""The diagnoser's model of a flight: its configuration, the parameter point (``Theta``), the per-arc runs and the
``Diagnoser`` that simulates the arcs in batches; shared by the pipeline, the nonlinear selection and the experiment
design (which import it; it imports none of them)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..core.environment import build_environment
from ..core.errors import MagsatError
from ..core.params import Params, validate_value
from . import stats
from .attribution import Settings, check_ranges
from .baseline import NUISANCE_KEYS, ArcPlan, baseline_params, orbit_period_s, plan_arcs, run_arc_members
from .channels import (CHANNELS, FIT_CHANNELS, SENSOR_CHANNELS, attitude_channels, attitude_pitch_rate, bin_average,
                       bin_edges, sensor_minus_attitude)
from .effects import Effect
from .flightdata import FlightData
from .linear import (N_PHASE_BINS, Arc, band_columns, phase_columns)

__all__ = ["DiagnosisConfig", "SelectionSettings", "Theta", "ArcRun", "Diagnoser", "flight_binned"]


@dataclass(frozen=True)
class SelectionSettings:
    candidates: int = 4            # the screening's leading effects refitted alone
    max_arcs: int = 8              # training arcs (evenly spaced) the comparison uses
    max_iter: int = 5              # Levenberg-Marquardt iterations per stage (within the prior, widened)
    prior_widen: float = 4.0       # widened bound: this many prior widths, centred on the prior
    noise_replicates: int = 16     # noisy closed-loop replicates at the fit for its bias and spread (0 = off)
    pair_replicates: int = 16      # replicates under each of two collinear hypotheses for their test (0 = off)

    @classmethod
    def from_mapping(cls, m: Mapping[str, Any]) -> "SelectionSettings":
        keys = {"select_candidates": "candidates", "select_max_arcs": "max_arcs", "select_max_iter": "max_iter",
                "prior_widen": "prior_widen", "interval_noise_replicates": "noise_replicates",
                "pair_test_replicates": "pair_replicates"}
        kw = {f: type(getattr(cls(), f))(m[k]) for k, f in keys.items() if k in m}
        out = cls(**kw)
        check_ranges({k: getattr(out, f) for k, f in keys.items()}, _SELECTION_RANGES)
        return out


#: valid ranges of the nonlinear comparison's settings (config keys of config/effects.yaml's diagnosis: block)
_SELECTION_RANGES = {"select_candidates": (1, 16), "select_max_arcs": (2, 64), "select_max_iter": (1, 50),
                     "prior_widen": (1.0, 100.0), "interval_noise_replicates": (0, 256),
                     "pair_test_replicates": (0, 256)}


CH = {c: i for i, c in enumerate(CHANNELS)}
#: noise seed of the first closed-loop replicate flight (the others follow it: + 1, + 2, ...)
_REPLICATE_SEED = 7_919_003
#: a channel's gap counts as "above the noise floor" when RMS_before^2 exceeds the floor^2 by this fraction
GAP_ABOVE_FLOOR = 0.25
FIT_IDX = [CH[c] for c in FIT_CHANNELS]


@dataclass(frozen=True)
class DiagnosisConfig:
    bin_s: float = 60.0
    arc_orbits: float = 1.5
    settle_s: float = 600.0
    record_every: int = 10
    refit_max_nfev: int = 4
    holdout_fraction: float = 0.4
    n_boot: int = 400
    ci_level: float = 0.9
    max_fit_arcs: int = 16
    max_holdout_arcs: int = 8
    train_days: float | None = None
    holdout_days: float | None = None
    settings: Settings = Settings()
    selection: SelectionSettings = SelectionSettings()
    effects: tuple[str, ...] | None = None     # restrict the library (None = all)

    @classmethod
    def from_mapping(cls, m: Mapping[str, Any], **kw: Any) -> "DiagnosisConfig":
        fields = {k: m[k] for k in ("bin_s", "arc_orbits", "settle_s", "record_every", "refit_max_nfev",
                                    "holdout_fraction", "n_boot", "ci_level", "max_fit_arcs", "max_holdout_arcs") if k in m}
        for k in ("record_every", "refit_max_nfev", "n_boot", "max_fit_arcs", "max_holdout_arcs"):
            if k in fields:
                fields[k] = int(fields[k])
        fields.update(kw)
        return cls(settings=Settings.from_mapping(m), selection=SelectionSettings.from_mapping(m), **fields)


@dataclass
class Theta:
    """Current values of the effect parameters (config keys) and which model-form switches are on."""

    values: dict[str, float] = field(default_factory=dict)
    switches: set[str] = field(default_factory=set)

    def copy(self) -> "Theta":
        return Theta(dict(self.values), set(self.switches))


# ---------------------------------------------------------------------------------------------- flight channels
def flight_binned(flight: FlightData, model: Params, edges: np.ndarray) -> dict[str, np.ndarray]:
    """The flight's channels averaged on the bin grid, plus the orbit angles at bin centres."""
    env = build_environment(model, flight.t_s)
    att = attitude_channels(flight.q_BN, env.r_N_m, env.v_N_m_s)
    out: dict[str, np.ndarray] = {}
    for name in ("ra_deg", "dec_deg", "roll_deg", "pitch_deg", "yaw_deg"):
        out[name], _ = bin_average(flight.t_s, att[name], edges)
    out["wheel_rpm"], _ = bin_average(flight.tach_t_s, flight.wheel_speed_rpm, edges)
    duty = np.any(np.abs(flight.coil_on) > 0.0, axis=1).astype(float) if flight.coil_on.size else np.zeros(0)
    out["coil_duty"], _ = bin_average(flight.coil_t_s, duty, edges)
    tc = 0.5 * (edges[:-1] + edges[1:])
    env_c = build_environment(model, tc)
    out["u_rad"] = np.mod(env_c.arg_latitude_rad, 2 * np.pi)
    out["f_rad"] = np.mod(env_c.true_anomaly_rad, 2 * np.pi)
    out["t_s"] = edges[:-1].copy()
    # raw white-noise level per channel (definitive attitude / tach samples), for scaling
    raw = {k: stats.robust_sigma(v) for k, v in att.items()}
    raw["wheel_rpm"] = stats.robust_sigma(flight.wheel_speed_rpm)
    # sensor channels (channels.SENSOR_CHANNELS): NaN throughout when the telemetry has no sensor outputs
    nb = edges.size - 1
    for name in SENSOR_CHANNELS:
        out[name] = np.full(nb, np.nan)
    per_bin: dict[str, float] = {}
    if flight.ir_t_s.size:
        ref = np.radians(np.stack([att["roll_deg"], att["pitch_deg"]], axis=1))
        ti, dif = sensor_minus_attitude(flight.ir_t_s, flight.ir_roll_pitch_rad, flight.t_s, ref)
        dif = np.degrees((dif + np.pi) % (2 * np.pi) - np.pi)
        for j, name in enumerate(SENSOR_CHANNELS[:2]):
            out[name], cnt = bin_average(ti, dif[:, j], edges)
            per_bin[name] = _per_bin_sigma(dif[:, j], cnt)
    if flight.gyro_t_s.size:
        rate = attitude_pitch_rate(flight.t_s, flight.q_BN)
        tg, dg = sensor_minus_attitude(flight.gyro_t_s, flight.gyro_rate_rad_s, flight.t_s, rate)
        name = SENSOR_CHANNELS[2]
        out[name], cnt = bin_average(tg, np.degrees(dg), edges)
        per_bin[name] = _per_bin_sigma(np.degrees(dg), cnt)
    out["_raw_sigma"] = raw  # type: ignore[assignment]
    out["_per_bin_sigma"] = per_bin  # type: ignore[assignment]
    return out


def _per_bin_sigma(x: np.ndarray, counts: np.ndarray) -> float:
    """Noise scale of a bin mean: the samples' robust sd over sqrt(median samples per bin) (units only; the AR
    noise model sets the real weights)."""
    s = stats.robust_sigma(x)
    n = float(np.median(counts[counts > 0])) if np.any(counts > 0) else 1.0
    return float(s / math.sqrt(max(n, 1.0))) if np.isfinite(s) and s > 0 else 1e-3


# ---------------------------------------------------------------------------------------------- the passes
@dataclass
class ArcRun:
    nominal: np.ndarray                  # (n_bins, C)
    nuisance: np.ndarray                 # (n_bins, C, q)
    columns: dict[str, np.ndarray]       # column id -> (n_bins, C) per unit parameter


class Diagnoser:
    """Holds one flight, the model, the library and the simulator; runs the passes."""

    def __init__(self, flight: FlightData, model: Params, library: Mapping[str, Effect], cfg: DiagnosisConfig,
                 simulate: Callable[..., Any] | None = None, progress: Callable[[str], None] | None = None) -> None:
        if simulate is None:
            from ..sim import simulate as _sim
            simulate = _sim
        self.simulate = simulate
        self.progress = progress or (lambda s: None)
        flight.check()
        self.flight = flight
        self.model = model.replace(epoch_utc=flight.epoch.strftime("%Y-%m-%dT%H:%M:%S.%f"))
        self.sim_model = baseline_params(self.model)
        names = cfg.effects if cfg.effects is not None else tuple(library)
        unknown = [n for n in names if n not in library]
        if unknown:
            raise MagsatError(f"unknown effect(s) {unknown}; the library has {', '.join(library)}")
        self.library = {n: library[n] for n in names}
        self.cfg = cfg
        self.sims = 0
        self.member_steps = 0
        self.env_cache: dict[Any, Any] = {}   # environment tables per arc, reused across the passes
        span = flight.t_end_s
        self.edges = bin_edges(0.0, span, cfg.bin_s)
        self.fb = flight_binned(flight, self.model, self.edges)
        self.period_s = orbit_period_s(self.model)
        arc_s = cfg.arc_orbits * self.period_s
        if cfg.train_days is not None:
            t_train = cfg.train_days * 86400.0
        else:
            t_train = span * (1.0 - cfg.holdout_fraction)
        t_hold_end = span if cfg.holdout_days is None else min(span, t_train + cfg.holdout_days * 86400.0)
        tb = self.fb["t_s"]
        self.train = plan_arcs(flight, self.fb, tb, self.model, arc_s, cfg.bin_s, 0.0, t_train)
        self.holdout = plan_arcs(flight, self.fb, tb, self.model, arc_s, cfg.bin_s, t_train, t_hold_end)
        self.arcs_available = (len(self.train), len(self.holdout))
        self.train = _thin(self.train, cfg.max_fit_arcs)
        self.holdout = _thin(self.holdout, cfg.max_holdout_arcs)
        if len(self.train) < 2:
            raise MagsatError(f"training span {t_train / 86400:.2f} d holds {len(self.train)} arc(s) of "
                              f"{arc_s / 3600:.2f} h; need >= 2 (give more --train days)")
        self.t_train_s = t_train
        self.t_hold_end_s = t_hold_end
        rs = self.fb["_raw_sigma"]
        n_per_bin = max(cfg.bin_s / max(np.median(np.diff(flight.t_s)), 1e-3), 1.0)
        self.scale = np.ones(len(CHANNELS))
        for c, name in enumerate(CHANNELS):
            s = rs.get(name, float("nan")) if isinstance(rs, dict) else float("nan")
            if name == "wheel_rpm":
                s = max(s if np.isfinite(s) else 0.0, float(self.model["tach_quantization_rpm"]) / math.sqrt(12.0),
                        1e-3)
                s /= math.sqrt(max(cfg.bin_s / max(np.median(np.diff(flight.tach_t_s)), 1e-3), 1.0)) \
                    if flight.tach_t_s.size > 1 else 1.0
            elif name == "coil_duty":
                s = 0.05
            elif name in SENSOR_CHANNELS:
                s = float(self.fb["_per_bin_sigma"].get(name, 1e-3))  # type: ignore[union-attr]
            else:
                s = (s if np.isfinite(s) and s > 0 else 1e-3) / math.sqrt(n_per_bin)
            self.scale[c] = s
        #: the fit channels these data hold (the sensor channels only with sensor telemetry)
        self.fit_names = tuple(c for c in FIT_CHANNELS if np.any(np.isfinite(self.fb[c])))
        self.fit_idx = [CH[c] for c in self.fit_names]

    # ------------------------------------------------------------------ params of the library
    def param_ids(self) -> list[tuple[str, str]]:
        """(effect, param id) for every fitted parameter: a config key, or the effect name for model-form."""
        out = []
        for n, e in self.library.items():
            if e.kind == "parameter":
                out += [(n, k.key) for k in e.keys]
            else:
                out.append((n, n))
        return out

    def _theta_members(self, theta: Theta) -> dict[str, float]:
        ov = dict(theta.values)
        for n in theta.switches:
            ov.update(self.library[n].batch_override)
        return ov

    def _global(self, theta: Theta) -> dict[str, Any]:
        g: dict[str, Any] = {}
        for n in theta.switches:
            e = self.library[n]
            if not e.batch_override:
                g.update(e.switch)
        return g

    def fd_member(self, pid: str, theta: Theta, base: Mapping[str, Any]) -> tuple[dict[str, Any], tuple[str, float]]:
        """The finite-difference member of parameter ``pid`` at ``theta``: ``base`` with ``pid`` moved by its step
        (towards the inside of its valid range), and the label (pid, step)."""
        pk = next(k for k in self.library[self._effect_of(pid)].keys if k.key == pid)
        v = theta.values.get(pid, pk.nominal)
        s = self._step(pid, v, pk.step)
        m = dict(base)
        m[pid] = v + s
        return m, (pid, s)

    def _step(self, key: str, value: float, step: float) -> float:
        try:
            validate_value(key, value + step)
            return step
        except MagsatError:
            return -step

    def run_arc(self, arc: ArcPlan, theta: Theta, params: Sequence[str] | None, nuisance: bool = True) -> ArcRun:
        """One arc: nominal at theta (+ nuisance members, + one member per requested parameter)."""
        base = self._theta_members(theta)
        members: list[dict[str, float]] = [dict(base)]
        labels: list[tuple[str, float]] = []
        if nuisance:
            for key, d in NUISANCE_KEYS:
                m = dict(base)
                m[key] = d
                members.append(m)
        sep_calls: list[str] = []
        for pid in (params if params is not None else [p for _, p in self.param_ids()]):
            if pid in self.library:                        # model-form effect
                e = self.library[pid]
                if e.batch_override:
                    m = dict(base)
                    for k, v in e.batch_override.items():
                        m[k] = 0.0 if pid in theta.switches else v
                    members.append(m)
                    labels.append((pid, -1.0 if pid in theta.switches else 1.0))
                else:
                    sep_calls.append(pid)
                continue
            m, lab = self.fd_member(pid, theta, base)
            members.append(m)
            labels.append(lab)
        g = self._global(theta)
        out = run_arc_members(self.simulate, self.sim_model, arc, members, self.cfg.record_every, g,
                              self.env_cache)
        self.sims += 1
        self.member_steps += len(members) * int(round((arc.t1_s - arc.t0_s) / float(self.model["control_period_s"])))
        nom = out[0]
        q = len(NUISANCE_KEYS) if nuisance else 0
        nuis = np.stack([(out[1 + j] - nom) / NUISANCE_KEYS[j][1] for j in range(q)], axis=2) if q else \
            np.zeros(nom.shape + (0,))
        cols = {}
        for j, (pid, s) in enumerate(labels):
            cols[pid] = (out[1 + q + j] - nom) / s
        for pid in sep_calls:
            e = self.library[pid]
            on = pid in theta.switches
            g2 = dict(g)
            if on:
                for k in e.switch:
                    g2[k] = self.sim_model[k] if self.sim_model[k] != e.switch[k] else _off_value(self.sim_model, k,
                                                                                                  e.switch[k])
            else:
                g2.update(e.switch)
            o2 = run_arc_members(self.simulate, self.sim_model, arc, [dict(base)], self.cfg.record_every, g2,
                                 self.env_cache)
            self.sims += 1
            self.member_steps += int(round((arc.t1_s - arc.t0_s) / float(self.model["control_period_s"])))
            cols[pid] = (o2[0] - nom) * (-1.0 if on else 1.0)
        return ArcRun(nom, nuis, cols)

    def replicates(self, theta: Theta, n: int) -> list[tuple[list[ArcPlan], list[np.ndarray]]]:
        """``n`` replicate flights of the training span at ``theta``, made as the flight was (``flight.
        generate_flight``: the closed loop with the model's sensor noise and quantization, the flight's power-on
        settings, ground commands and telemetry cadence, the downlink's noise; the model's own numerical
        resolution, no telemetry gaps), one fixed noise seed per replicate. Per replicate: the training arcs
        re-planned on its telemetry (the initial state estimated from it, as for the flight) and their binned
        channels (n_bins, len(CHANNELS))."""
        import dataclasses

        from .baseline import _settings_params, estimate_state, settings_at
        from .flight import flight_settings, generate_flight
        model = _settings_params(self.model, settings_at(self.flight, 0.0))     # the flight's power-on settings
        effects: dict[str, Any] = dict(theta.values)
        for name in theta.switches:
            effects.update(self.library[name].switch)
        # telemetry at the flight's own cadence (a graph's bag has every control step, a downlink every 10 s)
        dt = float(np.median(np.diff(self.flight.t_s))) if self.flight.t_s.size > 1 else 0.0
        cadence = max(int(round(dt / float(self.model["control_period_s"]))), 1) if dt > 0 else self.cfg.record_every
        st = {**flight_settings(), "record_every": cadence, "gaps_per_day": 0.0,
              "dynamics_substeps": int(self.model["dynamics_substeps"]),
              "magnetic_table_step_s": float(self.model["magnetic_table_step_s"])}
        out = []
        for b in range(n):
            fd, _ = generate_flight(effects, self.t_train_s / 86400.0, epoch_utc=str(self.model["epoch_utc"]),
                                    seed=_REPLICATE_SEED + b, model=model, commands=list(self.flight.commands),
                                    settings=st, simulate=self.simulate)
            self.member_steps += int(round(self.t_train_s / float(self.model["control_period_s"])))
            fb = flight_binned(fd, self.model, self.edges)
            plans, data = [], []
            for plan in self.train:
                x0 = estimate_state(fd, plan.t0_s, self.model, plan.settings.get("trim_boom_length_initial_m"))
                plans.append(dataclasses.replace(plan, x0=plan.x0 if x0 is None else x0))
                a = int(round(plan.t0_s / self.cfg.bin_s))
                data.append(np.stack([fb[c][a:a + plan.edges.size - 1] for c in CHANNELS], axis=1))
            out.append((plans, data))
            self.progress(f"interval: replicate flight {b + 1}/{n}")
        return out

    def run_nominal(self, plans: Sequence[ArcPlan], theta: Theta) -> np.ndarray:
        """The expected-value run at ``theta`` of one arc from several initial states (``plans``: the same arc,
        each with its own ``x0``), in one batched call; binned (len(plans), n_bins, len(CHANNELS))."""
        base = self._theta_members(theta)
        out = run_arc_members(self.simulate, self.sim_model, plans[0], [dict(base) for _ in plans],
                              self.cfg.record_every, self._global(theta), self.env_cache,
                              x0s=[p.x0 for p in plans])
        self.sims += 1
        self.member_steps += len(plans) * int(round((plans[0].t1_s - plans[0].t0_s)
                                                    / float(self.model["control_period_s"])))
        return out

    # ------------------------------------------------------------------ arcs for the regression
    def flight_arc(self, arc: ArcPlan) -> dict[str, np.ndarray]:
        a = int(round(arc.t0_s / self.cfg.bin_s))
        b = a + arc.edges.size - 1
        return {k: v[a:b] for k, v in self.fb.items() if isinstance(v, np.ndarray)}

    def make_arcs(self, plans: Sequence[ArcPlan], runs: Sequence[ArcRun], chan_idx: Sequence[int],
                  col_ids: Sequence[str], struct: bool, data: Sequence[np.ndarray] | None = None
                  ) -> tuple[list[Arc], list[str], dict[str, list[int]], dict[str, list[int]]]:
        """Arc objects on channels chan_idx: effect columns col_ids (+ band/phase columns if struct). ``data``: per
        plan, binned channels (n_bins, len(CHANNELS)) that stand in for the flight's (its gaps kept)."""
        arcs: list[Arc] = []
        labels: list[str] = list(col_ids)
        groups: dict[str, list[int]] = {}
        for i, cid in enumerate(col_ids):
            groups.setdefault(self._effect_of(cid), []).append(i)
        sgroups: dict[str, list[int]] = {}
        C = len(chan_idx)
        span = self.t_train_s
        if struct:
            pos = len(col_ids)
            for c in chan_idx:
                names = ["secular"] * 2 + ["1/rev"] * 2 + ["2/rev"] * 2 + ["multi-day"] * 3
                for j, bname in enumerate(names):
                    sgroups.setdefault(f"{CHANNELS[c]} {bname}", []).append(pos + j)
                    labels.append(f"{CHANNELS[c]} {bname} {j}")
                pos += len(names)
                for ang in ("u", "f"):
                    for j in range(N_PHASE_BINS):
                        sgroups.setdefault(f"{CHANNELS[c]} phase-{ang}", []).append(pos + j)
                        labels.append(f"{CHANNELS[c]} {ang}-bin {j}")
                    pos += N_PHASE_BINS
        for k, (plan, run) in enumerate(zip(plans, runs)):
            fa = self.flight_arc(plan)
            n = run.nominal.shape[0]
            sc = self.scale[list(chan_idx)]
            y = np.stack([fa[CHANNELS[c]] for c in chan_idx], axis=1)[:n]
            if data is not None:
                y = np.where(np.isfinite(y), data[k][:n][:, list(chan_idx)], np.nan)
            resid = (y - run.nominal[:, chan_idx]) / sc
            if "ra_deg" in [CHANNELS[c] for c in chan_idx]:
                j = [CHANNELS[c] for c in chan_idx].index("ra_deg")
                resid[:, j] = ((resid[:, j] * sc[j] + 180.0) % 360.0 - 180.0) / sc[j]
            nuis = run.nuisance[:, chan_idx, :] / sc[None, :, None]
            extra = []
            if "wheel_rpm" in [CHANNELS[c] for c in chan_idx]:
                w = np.zeros((n, C, 1))
                w[:, [CHANNELS[c] for c in chan_idx].index("wheel_rpm"), 0] = 1.0
                extra.append(w)
            nuis = np.concatenate([nuis] + extra, axis=2) if extra else nuis
            cols = [run.columns[cid][:, chan_idx] / sc[None, :] for cid in col_ids]
            colarr = np.stack(cols, axis=2) if cols else np.zeros((n, C, 0))
            if struct:
                tt = fa["t_s"][:n] + 0.5 * self.cfg.bin_s
                bc, _ = band_columns(tt, fa["u_rad"][:n], 0.0, span)
                pu = phase_columns(fa["u_rad"][:n])
                pf = phase_columns(fa["f_rad"][:n])
                blocks = []
                for ci in range(C):
                    for M in (bc, pu, pf):
                        blk = np.zeros((n, C, M.shape[1]))
                        blk[:, ci, :] = M
                        blocks.append(blk)
                colarr = np.concatenate([colarr] + blocks, axis=2)
            use = (fa["t_s"][:n] - plan.t0_s) >= self.cfg.settle_s
            arcs.append(Arc(fa["t_s"][:n], fa["u_rad"][:n], fa["f_rad"][:n], resid, nuis, colarr, use))
        return arcs, labels, groups, sgroups

    def _effect_of(self, cid: str) -> str:
        if cid in self.library:
            return cid
        for n, e in self.library.items():
            if any(k.key == cid for k in e.keys):
                return n
        raise KeyError(cid)

    def run_all(self, plans: Sequence[ArcPlan], theta: Theta, params: Sequence[str] | None, what: str) -> list[ArcRun]:
        out = []
        for i, a in enumerate(plans):
            out.append(self.run_arc(a, theta, params))
            self.progress(f"{what}: arc {i + 1}/{len(plans)}")
        return out


def _thin(plans: list[ArcPlan], n_max: int) -> list[ArcPlan]:
    """At most n_max arcs, evenly spaced over the span (the batched passes cost grows with the arcs used)."""
    if n_max <= 0 or len(plans) <= n_max:
        return plans
    idx = np.unique(np.round(np.linspace(0, len(plans) - 1, n_max)).astype(int))
    return [plans[i] for i in idx]


def _off_value(p: Params, key: str, on_value: Any) -> Any:
    """The nominal value of a switch key (used when the base has the switch on)."""
    return p[key]


# ---------------------------------------------------------------------------------------------- the diagnosis
def _theta_after(d: Diagnoser, theta: Theta, selected: Sequence[str], beta: Mapping[str, np.ndarray]) -> Theta:
    t = theta.copy()
    for n in selected:
        e = d.library[n]
        if e.kind == "parameter":
            for k, b in zip(e.keys, beta[n]):
                v = t.values.get(k.key, k.nominal) + float(b)
                lim = _limits(k.key)
                t.values[k.key] = float(np.clip(v, lim[0], lim[1]))
        else:
            a = (1.0 if n in t.switches else 0.0) + float(beta[n][0])
            if a > 0.5:
                t.switches.add(n)
            else:
                t.switches.discard(n)
    return t


def _limits(key: str) -> tuple[float, float]:
    from ..core.schema import load_schema
    spec = load_schema().get(key)
    if spec is None or spec.type != "number" or spec.range is None:
        return -np.inf, np.inf
    return float(spec.range[0]), float(spec.range[1])


def _whitened_vector(arcs: Sequence[Arc], models: Sequence[stats.ArModel]) -> tuple[np.ndarray, list[np.ndarray]]:
    """Stacked whitened, nuisance-projected residual and the matching projected columns per arc."""
    from .linear import _project, _stack_whitened
    rs, Ss = [], []
    for a in arcs:
        r, N, S = _stack_whitened(a, models)
        r, S, _ = _project(r, N, S)
        rs.append(r)
        Ss.append(S)
    return np.concatenate(rs), Ss


