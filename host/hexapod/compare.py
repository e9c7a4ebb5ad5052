"""Measured foot forces against the simulated gait (paper Figs 13-14).

Reads a capture in the host tool's schema (:mod:`hexapod.daq`: ``run.csv``
with ``host_t_s`` and ``<channel>_N`` columns, ``run.events.csv`` with the
robot's phase events on the same clock, ``run.meta.json``), maps channels to
legs, aligns the periodic simulated normal force of each measured leg with the
measurement and reports the error.

Alignment: with phase events, each event ``support=<legs>`` at host time t is
matched with the simulated moments the support set becomes those legs; the
offset is their circular mean over the gait period. Without events, the offset
maximises the circular cross-correlation of the measurement (folded onto one
period) with the simulated cycle, summed over the measured legs. Either way
the residual timing offset is the lag (within half a period) that best
correlates the aligned curves.
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import daq
from . import robot as robot_mod


@dataclass
class Cycle:
    """One period of the simulated gait, sampled uniformly from phase 0."""

    t_s: np.ndarray          #: (n,) 0 .. period - dt
    fz_N: np.ndarray         #: (n, 6) simulated normal force per leg
    support: np.ndarray      #: (n, 6) bool
    period_s: float

    def __post_init__(self):
        if len(self.t_s) < 4 or not self.period_s > 0:
            raise ValueError("a simulated cycle needs at least 4 samples and a positive period")

    @property
    def dt_s(self) -> float:
        return self.period_s / len(self.t_s)

    def at(self, t_s, offset_s: float) -> np.ndarray:
        """Simulated forces (len(t), 6) at measurement times, sim phase = t - offset."""
        ph = np.mod(np.asarray(t_s, dtype=float) - offset_s, self.period_s)
        tt = np.concatenate((self.t_s, [self.period_s]))
        ff = np.vstack((self.fz_N, self.fz_N[:1]))
        return np.stack([np.interp(ph, tt, ff[:, k]) for k in range(ff.shape[1])], axis=1)

    def transitions(self) -> list[tuple[float, frozenset[int]]]:
        """(phase time, support set as leg numbers) where the support set changes."""
        s = self.support
        prev = np.roll(s, 1, axis=0)
        idx = np.flatnonzero(np.any(s != prev, axis=1))
        return [(float(self.t_s[i]), frozenset(int(k) + 1 for k in np.flatnonzero(s[i]))) for i in idx]


@dataclass
class Measured:
    t_s: np.ndarray                       #: host time of each row
    forces_N: dict[int, np.ndarray]       #: leg index (0-based) -> normal force
    channel_of_leg: dict[int, str]
    events: list[tuple[float, frozenset[int]]] = field(default_factory=list)  #: phase events
    meta: dict = field(default_factory=dict)


def leg_for_channel(name: str, rb: robot_mod.Robot) -> int | None:
    """Leg index a channel name means: a leg name (``LF``), ``leg3``, ``L3``, ``F3``, ``foot3``."""
    base = name[:-2] if name.endswith("_N") else name
    for leg in rb.legs:
        if base.upper() == leg.name.upper():
            return leg.index
    m = re.fullmatch(r"(?:leg|foot|l|f)_?(\d)", base, flags=re.IGNORECASE)
    if m and 1 <= int(m.group(1)) <= len(rb.legs):
        return int(m.group(1)) - 1
    return None


def read_events(path: str | Path) -> list[tuple[float, frozenset[int]]]:
    """Phase events of a capture's ``.events.csv``: (host time, support legs)."""
    p = Path(path)
    if not p.exists():
        return []
    out = []
    with open(p, newline="") as f:
        for row in csv.DictReader(f):
            if row.get("event") != "phase" or not row.get("support", "").isdigit():
                continue
            try:
                t = float(row["host_t_s"])
            except (KeyError, ValueError):
                continue
            out.append((t, frozenset(int(c) for c in row["support"])))
    return out


def load_measured(path: str | Path, rb: robot_mod.Robot, mapping: dict[str, str] | None = None) -> Measured:
    """A capture and its phase events; ``mapping`` names legs for channels ({"ch1": "LF"})."""
    cols, meta = daq.read_capture(path)
    if "host_t_s" not in cols:
        raise ValueError(f"{path}: no host_t_s column (not a capture in the {daq.SCHEMA} schema)")
    names = {leg.name.upper(): leg.index for leg in rb.legs}
    forces: dict[int, np.ndarray] = {}
    chan: dict[int, str] = {}
    mapping = mapping or {}
    for col, val in cols.items():
        if not col.endswith("_N"):
            continue
        ch = col[:-2]
        if ch in mapping:
            target = mapping[ch]
            leg = names.get(target.upper())
            if leg is None and target.isdigit() and 1 <= int(target) <= len(rb.legs):
                leg = int(target) - 1
            if leg is None:
                raise ValueError(f"channel {ch}: unknown leg {target!r} (use a leg name or number)")
        else:
            leg = leg_for_channel(ch, rb)
        if leg is None:
            continue
        if leg in forces:
            raise ValueError(f"channels {chan[leg]} and {ch} both measure leg {leg + 1}")
        forces[leg], chan[leg] = val, ch
    unknown = set(mapping) - {c[:-2] for c in cols if c.endswith("_N")}
    if unknown:
        raise ValueError(f"no channel(s) {sorted(unknown)} in {path}")
    if not forces:
        raise ValueError(f"{path}: no force channel names a leg; map them, e.g. --map ch1=LF")
    _, ev_path = daq.sidecar_paths(path)
    return Measured(cols["host_t_s"], forces, chan, read_events(ev_path), meta)


def offset_from_events(events, cycle: Cycle) -> float | None:
    """Circular mean of event time minus the matching simulated transition.

    Support sets that occur once a cycle fix the estimate first; sets that
    occur more often (all six feet down between tripods) then take the
    candidate nearest to it."""
    trans = cycle.transitions()
    T = cycle.period_s
    matched = [(t, [tt for tt, s in trans if s == legs]) for t, legs in events]
    unique = [2 * np.pi * (t - c[0]) / T for t, c in matched if len(c) == 1]
    multi = [(t, c) for t, c in matched if len(c) > 1]
    angles = list(unique)
    if multi:
        if not angles:
            angles.append(2 * np.pi * (multi[0][0] - multi[0][1][0]) / T)
            multi = multi[1:]
        ref = np.angle(np.mean(np.exp(1j * np.array(angles))))
        for t, cands in multi:
            a = 2 * np.pi * (t - np.array(cands)) / T
            angles.append(float(a[np.argmin(np.abs(np.angle(np.exp(1j * (a - ref)))))]))
    if not angles:
        return None
    return float(np.mod(np.angle(np.mean(np.exp(1j * np.array(angles)))) * T / (2 * np.pi), T))


def _uniform(t_s, y, dt_s):
    tu = np.arange(t_s[0], t_s[-1], dt_s)
    return tu, np.interp(tu, t_s, y)


def offset_from_xcorr(t_s, measured: dict[int, np.ndarray], cycle: Cycle) -> float:
    """Offset maximising the circular cross-correlation over the measured legs."""
    n, dt = len(cycle.t_s), cycle.dt_s
    total = np.zeros(n)
    for leg, y in measured.items():
        tu, yu = _uniform(np.asarray(t_s), y, dt)
        h = np.bincount(np.arange(len(yu)) % n, weights=yu - yu.mean(), minlength=n)
        s = cycle.fz_N[:, leg] - cycle.fz_N[:, leg].mean()
        total += np.real(np.fft.ifft(np.fft.fft(h) * np.conj(np.fft.fft(s))))
    k = int(np.argmax(total))
    return float(np.mod(t_s[0] + k * dt, cycle.period_s))


def residual_lag_s(t_s, meas, sim, dt_s: float, max_lag_s: float) -> float:
    """Lag of ``meas`` behind ``sim`` (s) with the best correlation, |lag| <= max_lag_s."""
    tu, m = _uniform(np.asarray(t_s), meas, dt_s)
    _, s = _uniform(np.asarray(t_s), sim, dt_s)
    m, s = m - m.mean(), s - s.mean()
    nfft = 1 << int(np.ceil(np.log2(2 * len(m))))
    c = np.fft.irfft(np.fft.rfft(m, nfft) * np.conj(np.fft.rfft(s, nfft)), nfft)
    k = int(max_lag_s / dt_s)
    lags = np.r_[np.arange(0, k + 1), np.arange(-k, 0)]
    vals = c[lags % nfft]
    return float(lags[int(np.argmax(vals))] * dt_s)


@dataclass
class LegResult:
    leg: int
    channel: str
    rmse_N: float
    peak_measured_N: float
    peak_simulated_N: float
    correlation: float
    timing_offset_s: float

    @property
    def peak_error_N(self) -> float:
        return self.peak_measured_N - self.peak_simulated_N


@dataclass
class Comparison:
    method: str                  #: "events" or "xcorr"
    offset_s: float              #: sim phase = host time - offset (mod period)
    window_s: tuple[float, float]
    t_s: np.ndarray
    measured_N: dict[int, np.ndarray]
    simulated_N: dict[int, np.ndarray]
    legs: list[LegResult]


def compare(meas: Measured, cycle: Cycle, *, method: str = "auto") -> Comparison:
    """Align and score; ``method`` is ``auto`` (events when any), ``events`` or ``xcorr``."""
    if method not in ("auto", "events", "xcorr"):
        raise ValueError(f"alignment method {method!r}: use auto, events or xcorr")
    t = np.asarray(meas.t_s, dtype=float)
    if len(t) < 8 or not np.all(np.diff(t) >= 0) or not t[-1] > t[0]:
        raise ValueError("the capture needs at least 8 rows with increasing host_t_s")
    offset = None
    used = "xcorr"
    if method in ("auto", "events") and meas.events:
        offset = offset_from_events(meas.events, cycle)
        used = "events"
    if offset is None:
        if method == "events":
            raise ValueError("no phase event matches a support set of the simulated gait")
        offset = offset_from_xcorr(t, meas.forces_N, cycle)
        used = "xcorr"
    if used == "events":
        ev_t = [e[0] for e in meas.events]
        lo, hi = max(t[0], min(ev_t)), min(t[-1], max(ev_t))
    else:
        lo, hi = float(t[0]), float(t[-1])
    sel = (t >= lo) & (t <= hi)
    if sel.sum() < 8:
        raise ValueError(f"fewer than 8 samples between {lo:.3f} and {hi:.3f} s (the walk's events)")
    ts = t[sel]
    sim_all = cycle.at(ts, offset)
    results, m_out, s_out = [], {}, {}
    for leg, y in sorted(meas.forces_N.items()):
        m, s = np.asarray(y, dtype=float)[sel], sim_all[:, leg]
        m_out[leg], s_out[leg] = m, s
        corr = float(np.corrcoef(m, s)[0, 1]) if m.std() > 0 and s.std() > 0 else float("nan")
        lag = residual_lag_s(ts, m, s, cycle.dt_s, cycle.period_s / 2)
        results.append(LegResult(leg, meas.channel_of_leg[leg], float(np.sqrt(np.mean((m - s) ** 2))),
                                 float(m.max()), float(s.max()), corr, lag))
    return Comparison(used, offset, (float(lo), float(hi)), ts, m_out, s_out, results)


def report(cmp: Comparison, rb: robot_mod.Robot) -> str:
    lines = [f"aligned by {cmp.method}: offset {cmp.offset_s:.4f} s, window {cmp.window_s[0]:.3f}"
             f" .. {cmp.window_s[1]:.3f} s, {len(cmp.t_s)} samples"]
    lines.append(f"{'leg':<7} {'channel':<8} {'rmse_N':>8} {'peak_err_N':>10} {'corr':>6} {'lag_s':>7}")
    for r in cmp.legs:
        lines.append(f"{r.leg + 1} {rb.legs[r.leg].name:<5} {r.channel:<8} {r.rmse_N:8.3f} {r.peak_error_N:10.3f} "
                     f"{r.correlation:6.3f} {r.timing_offset_s:7.3f}")
    return "\n".join(lines)
