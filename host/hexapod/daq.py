"""DAQ samples: line parsing, channel calibration and the capture CSV schema.

Input: one sample per line, comma-separated numbers, optionally led by a
sample counter and a device time: ``[counter,][device_time,]ch1,...,chN``.
Parsing is vectorised over every complete line of a received chunk; a line
with the wrong field count or anything but a number in a field is malformed:
counted, kept as an example, never turned into a row.

Output schema (capture and import write the same): a header row
``host_t_s,sample[,device_t_s],<channel>_N...`` then one row per sample.
``host_t_s`` is :data:`hexapod.link.clock` minus the run's start, so robot
events stamped on the same clock line up; forces are newtons after
calibration ``force_N = gain_N_per_unit * raw + offset_N`` (tare included).
"""

from __future__ import annotations

import io
import json
import math
import os
import re
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

SCHEMA = "hexapod-daq-csv/1"
DEVICE_TIME_UNITS_S = {"s": 1.0, "ms": 1e-3, "us": 1e-6}
#: A chunk with no line end this long is a device that is not sending lines.
MAX_LINE_BYTES = 512

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_ALLOWED = np.zeros(256, dtype=bool)
_ALLOWED[np.frombuffer(b"0123456789.+-eE ,\t\r\n", dtype=np.uint8)] = True


@dataclass
class Channel:
    """One force channel: raw DAQ units -> newtons."""

    name: str
    gain_N_per_unit: float = 1.0
    offset_N: float = 0.0

    def __post_init__(self):
        if not _NAME.match(self.name):
            raise ValueError(f"channel name {self.name!r}: letters, digits and _ only, starting with a letter")
        if not (math.isfinite(self.gain_N_per_unit) and math.isfinite(self.offset_N)):
            raise ValueError(f"channel {self.name}: gain and offset must be finite numbers")

    @property
    def column(self) -> str:
        return f"{self.name}_N"


def make_channels(spec: str | int, calibration: dict | None = None) -> list[Channel]:
    """Channels from ``6`` or ``"LF,RM"`` and a ``{name: {gain, offset}}`` table."""
    if isinstance(spec, int) or str(spec).isdigit():
        n = int(spec)
        if not 1 <= n <= 64:
            raise ValueError(f"channel count {n}: must be 1..64")
        names = [f"ch{i + 1}" for i in range(n)]
    else:
        names = [s.strip() for s in str(spec).split(",") if s.strip()]
    if len(set(names)) != len(names):
        raise ValueError(f"channel names repeat: {names}")
    cal = calibration or {}
    unknown = set(cal) - set(names)
    if unknown:
        raise ValueError(f"calibration for unknown channel(s) {sorted(unknown)}; channels are {names}")
    chans = []
    for n in names:
        c = cal.get(n, {})
        extra = set(c) - {"gain", "offset"}
        if extra:
            raise ValueError(f"calibration of {n}: unknown key(s) {sorted(extra)} (use gain, offset)")
        chans.append(Channel(n, float(c.get("gain", 1.0)), float(c.get("offset", 0.0))))
    return chans


def load_calibration(path: str | os.PathLike) -> dict:
    """A TOML file with one table per channel: ``[LF] gain = 0.0098  offset = -2.1``."""
    try:
        data = tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"calibration file {path}: {exc}") from None
    if not all(isinstance(v, dict) for v in data.values()):
        raise ValueError(f"calibration file {path}: expected one [channel] table per channel")
    return data


@dataclass(frozen=True)
class LineFormat:
    n_channels: int
    counter: bool = True
    device_time: bool = True
    device_time_unit: str = "ms"

    def __post_init__(self):
        if self.device_time_unit not in DEVICE_TIME_UNITS_S:
            raise ValueError(f"device time unit {self.device_time_unit!r}: one of {sorted(DEVICE_TIME_UNITS_S)}")

    @property
    def n_fields(self) -> int:
        return self.n_channels + int(self.counter) + int(self.device_time)


@dataclass
class Block:
    """The samples of one received chunk."""

    host_t_s: np.ndarray          #: (n,) host clock, absolute
    counter: np.ndarray | None    #: (n,) device counter, int64
    device_t_s: np.ndarray | None
    raw: np.ndarray               #: (n, channels)
    n_malformed: int = 0
    malformed_examples: list[bytes] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.host_t_s)


class LineParser:
    """Turns received bytes into :class:`Block` s, keeping a partial last line."""

    def __init__(self, fmt: LineFormat, *, byte_time_s: float = 0.0):
        self.fmt = fmt
        self.byte_time_s = byte_time_s   # one byte's time on the wire (10 bits / baud)
        self._rest = b""
        self._last_t = -math.inf

    def feed(self, data: bytes, t_now: float) -> Block:
        buf = self._rest + data
        cut = max(buf.rfind(b"\n"), buf.rfind(b"\r")) + 1
        self._rest = buf[cut:]
        n_bad, examples = 0, []
        if len(self._rest) > MAX_LINE_BYTES:
            n_bad, examples, self._rest = 1, [self._rest[:80]], b""
        blk = self._parse(buf[:cut], len(buf), t_now)
        blk.n_malformed += n_bad
        blk.malformed_examples = (examples + blk.malformed_examples)[:5]
        return blk

    def flush(self) -> int:
        """Drop the partial line left at the end (a disconnect); 1 if there was one."""
        had = int(bool(self._rest.strip()))
        self._rest = b""
        return had

    def _empty(self) -> Block:
        f = self.fmt
        return Block(np.empty(0), np.empty(0, np.int64) if f.counter else None,
                     np.empty(0) if f.device_time else None, np.empty((0, f.n_channels)))

    def _parse(self, body: bytes, buf_len: int, t_now: float) -> Block:
        if not body:
            return self._empty()
        a = np.frombuffer(body, dtype=np.uint8)
        is_end = (a == 10) | (a == 13)
        ends = np.flatnonzero(is_end)
        starts = np.r_[0, ends[:-1] + 1]
        nonempty = ends > starts
        comma = a == 44
        # A field is empty when a comma touches another comma or a line edge.
        prev_edge = np.r_[True, is_end[:-1] | comma[:-1]]
        next_edge = np.r_[is_end[1:] | comma[1:], True]
        empty_field = comma & (prev_edge | next_edge)
        per_line = np.add.reduceat(np.stack([~_ALLOWED[a], comma, empty_field]).astype(np.int32),
                                   starts, axis=1)
        good = nonempty & (per_line[0] == 0) & (per_line[1] == self.fmt.n_fields - 1) & (per_line[2] == 0)
        values, good = self._numbers(a, is_end, starts, ends, good)
        bad_idx = np.flatnonzero(nonempty & ~good)
        examples = [bytes(a[starts[i]:ends[i]][:80]) for i in bad_idx[:5]]
        # Host time of each line's end: bytes after it in this chunk were still on the wire.
        t = t_now - (buf_len - 1 - ends[good]) * self.byte_time_s
        t = np.maximum(t, self._last_t)
        if len(t):
            self._last_t = float(t[-1])
        f = self.fmt
        col = 0
        counter = device_t = None
        if f.counter:
            counter = values[:, col].astype(np.int64)
            col += 1
        if f.device_time:
            device_t = values[:, col] * DEVICE_TIME_UNITS_S[f.device_time_unit]
            col += 1
        return Block(t, counter, device_t, values[:, col:], len(bad_idx), examples)

    def _numbers(self, a, is_end, starts, ends, good):
        nf = self.fmt.n_fields
        if not good.any():
            return np.empty((0, nf)), good
        line_of_byte = np.cumsum(np.r_[0, is_end[:-1]])
        text = a[good[line_of_byte]].copy()
        text[text == 13] = 10
        try:
            vals = np.loadtxt(io.BytesIO(text.tobytes()), delimiter=",", ndmin=2)
            if vals.shape[1] == nf and np.isfinite(vals).all():
                return vals, good
        except ValueError:
            pass
        # Rare path: a line passed the character check but is not numbers ("1-2", "e").
        good = good.copy()
        rows = []
        for i in np.flatnonzero(good):
            try:
                row = [float(x) for x in bytes(a[starts[i]:ends[i]]).split(b",")]
            except ValueError:
                row = None
            if row is None or not all(math.isfinite(v) for v in row):
                good[i] = False
            else:
                rows.append(row)
        return np.array(rows, dtype=float).reshape(-1, nf), good


def calibrate(raw: np.ndarray, channels: list[Channel], tare_N: np.ndarray | None = None) -> np.ndarray:
    """Newtons from raw values, (n, channels)."""
    gain = np.array([c.gain_N_per_unit for c in channels])
    off = np.array([c.offset_N for c in channels])
    out = raw * gain + off
    return out if tare_N is None else out + tare_N


def columns(channels: list[Channel], device_time: bool) -> list[str]:
    return ["host_t_s", "sample"] + (["device_t_s"] if device_time else []) + [c.column for c in channels]


def format_rows(host_t_s: np.ndarray, sample: np.ndarray, device_t_s: np.ndarray | None,
                forces_N: np.ndarray) -> str:
    """CSV text of whole rows, each ending in a newline."""
    n = len(host_t_s)
    if n == 0:
        return ""
    cols = [host_t_s[:, None], sample[:, None].astype(float)]
    fmt = "%.6f,%d"
    if device_t_s is not None:
        cols.append(device_t_s[:, None])
        fmt += ",%.6f"
    cols.append(forces_N)
    fmt += ",%.5f" * forces_N.shape[1] + "\n"
    table = np.hstack(cols)
    return "".join([fmt % tuple(r) for r in table.tolist()])


def write_json_atomic(path: str | os.PathLike, data: dict) -> None:
    """Replace ``path`` in one rename, so a reader never sees half a file."""
    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=_jsonable) + "\n")
    os.replace(tmp, p)


def _jsonable(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if hasattr(o, "__dataclass_fields__"):
        return asdict(o)
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")


def sidecar_paths(out_csv: str | os.PathLike) -> tuple[Path, Path]:
    """``run.csv`` -> (``run.meta.json``, ``run.events.csv``)."""
    p = Path(out_csv)
    stem = p.name[:-4] if p.name.lower().endswith(".csv") else p.name
    return p.with_name(stem + ".meta.json"), p.with_name(stem + ".events.csv")


def read_capture(path: str | os.PathLike) -> tuple[dict[str, np.ndarray], dict]:
    """A capture CSV as ``{column: array}`` and its metadata (empty when no sidecar)."""
    p = Path(path)
    with open(p) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(p, delimiter=",", skiprows=1, ndmin=2)
    if data.size == 0:
        data = np.empty((0, len(header)))
    meta_p, _ = sidecar_paths(p)
    meta = json.loads(meta_p.read_text()) if meta_p.exists() else {}
    return {h: data[:, i] for i, h in enumerate(header)}, meta
