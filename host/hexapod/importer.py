"""CSV files exported by lab DAQ software, into the capture schema (:mod:`hexapod.daq`).

Such files start with header lines (device, date, rate), then a row of column
names, then numbers; the delimiter may be a comma, semicolon, tab, bar or
white space and the decimal mark a comma. The layout is found from the file
itself (override with ``delimiter=``/``decimal=``); the numbers are parsed in
one vectorised pass.

Column roles: a time column (``time``, ``t``, ``zeit``, ``timestamp`` ...,
unit from ``[s]``/``(ms)``/``_us``), a sample counter (``sample``, ``index``,
``scan`` ...) and force channels (unit ``N``, ``kN``, ``mN``, ``lbf`` or
``kgf``; anything else needs a calibration).
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import daq, robot as robot_mod

DELIMITERS = ("\t", ";", "|", ",", " ")
TIME_WORDS = ("time", "t", "zeit", "timestamp", "elapsed", "sec", "seconds")
COUNTER_WORDS = ("sample", "samples", "index", "idx", "n", "no", "nr", "count", "counter", "scan")
TIME_UNITS_S = {"s": 1.0, "sec": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "min": 60.0}
FORCE_UNITS_N = {"n": 1.0, "kn": 1e3, "mn": 1e-3, "lbf": 4.4482216152605, "kgf": 9.80665}
_NUM = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$")
_UNIT = re.compile(r"^(.*?)\s*(?:\[([^\]]*)\]|\(([^)]*)\)|_(ms|us|s|n|kn|mn|lbf|kgf))\s*$", re.I)
SNIFF_LINES = 200
_RATE = re.compile(r"(?:sample\s*rate|sampling\s*rate|rate|fs)\s*[:=;\t ]\s*([\d.,]+)\s*(k?)hz", re.I)


class ExportFormatError(ValueError):
    """The file cannot be read as a DAQ export; the message says where and why."""


@dataclass
class Layout:
    delimiter: str
    decimal: str
    header_lines: list[str]
    names: list[str]
    first_data_line: int           #: 0-based line index
    n_fields: int


@dataclass
class Imported:
    host_t_s: np.ndarray
    sample: np.ndarray
    device_t_s: np.ndarray | None
    forces_N: np.ndarray
    channels: list[daq.Channel]
    layout: Layout
    notes: list[str] = field(default_factory=list)


def _split(line: str, delim: str) -> list[str]:
    return line.split() if delim == " " else [f.strip() for f in line.split(delim)]


def _numeric(fields: list[str], decimal: str) -> bool:
    if not fields:
        return False
    for f in fields:
        if not _NUM.match(f):
            return False
        if decimal == "." and "," in f:
            return False
    return True


def sniff(lines: list[str], delimiter: str | None = None, decimal: str | None = None) -> Layout:
    """Delimiter, decimal mark, header lines, column names and where the numbers start."""
    head = lines[:SNIFF_LINES]
    delims = [delimiter] if delimiter else list(DELIMITERS)
    best = None
    for d in delims:
        for dec in ([decimal] if decimal else [".", ","]):
            if d == "," and dec == ",":
                continue
            rows = [_split(l, d) for l in head]
            ok = [bool(l.strip()) and _numeric(r, dec) and len(r) >= 2 for l, r in zip(head, rows)]
            # The data block: the longest run of numeric rows with one field count.
            start = run = 0
            best_here = (0, 0, 0)
            for i, good in enumerate(ok):
                if good and run and len(rows[i]) == len(rows[i - 1]):
                    run += 1
                elif good:
                    start, run = i, 1
                else:
                    run = 0
                if run > best_here[0]:
                    best_here = (run, start, len(rows[i]))
            cand = (best_here[0], best_here[2], d, dec, best_here[1])
            if best is None or cand[:2] > best[:2]:
                best = cand
    if best is None or best[0] < 2:
        raise ExportFormatError("no block of numeric rows found (check the delimiter and decimal mark)")
    _, nf, d, dec, start = best
    names: list[str] = []
    header_end = start
    for i in range(start - 1, -1, -1):
        if not lines[i].strip():
            continue
        f = _split(lines[i], d)
        if len(f) == nf and not _numeric(f, dec):
            names, header_end = f, i
        break
    if not names:
        names = [f"ch{i + 1}" for i in range(nf)]
    return Layout(d, dec, [l for l in lines[:header_end] if l.strip()], names, start, nf)


def _unit(name: str) -> tuple[str, str]:
    m = _UNIT.match(name.strip())
    if not m:
        return name.strip(), ""
    return m.group(1).strip(), (m.group(2) or m.group(3) or m.group(4) or "").strip()


def _clean(name: str, used: set[str]) -> str:
    base = re.sub(r"[^A-Za-z0-9_]+", "_", name).strip("_") or "ch"
    if not base[0].isalpha():
        base = "ch_" + base
    out, k = base, 2
    while out in used:
        out, k = f"{base}_{k}", k + 1
    used.add(out)
    return out


def read_export(path: str | Path, *, delimiter: str | None = None, decimal: str | None = None,
                rate_hz: float | None = None, calibration: dict | None = None) -> Imported:
    """Parse a lab DAQ export; see the module docstring."""
    raw = Path(path).read_bytes()
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    lines = text.splitlines()
    lay = sniff(lines, delimiter, decimal)
    data_lines = lines[lay.first_data_line:]
    # A footer ("End of data") ends the block; blank lines are skipped.
    tail = [i for i, l in enumerate(data_lines) if l.strip()]
    last = len(data_lines)
    for i in reversed(tail):
        if _numeric(_split(data_lines[i], lay.delimiter), lay.decimal):
            last = i + 1
            break
    notes = []
    if last < len(data_lines) and any(l.strip() for l in data_lines[last:]):
        notes.append(f"ignored {sum(1 for l in data_lines[last:] if l.strip())} footer line(s)")
    block = "\n".join(data_lines[:last])
    if lay.decimal == ",":
        block = block.replace(",", ".")
    try:
        table = np.loadtxt(io.StringIO(block), delimiter=None if lay.delimiter == " " else lay.delimiter,
                           ndmin=2)
    except ValueError as exc:
        m = re.search(r"row (\d+)", str(exc))
        where = f"line {lay.first_data_line + int(m.group(1))}" if m else "the data block"
        raise ExportFormatError(f"{path}: {where}: {exc}") from None
    if table.shape[1] != lay.n_fields:
        raise ExportFormatError(f"{path}: rows have {table.shape[1]} fields, the header {lay.n_fields}")
    roles = _roles(lay.names)
    t_col, n_col, ch_cols = roles
    device_t = None
    if t_col is not None:
        unit = _unit(lay.names[t_col])[1].lower()
        scale = TIME_UNITS_S.get(unit, 1.0)
        if unit and unit not in TIME_UNITS_S:
            raise ExportFormatError(f"{path}: time column '{lay.names[t_col]}': unknown unit '{unit}'")
        device_t = table[:, t_col] * scale
        host_t = device_t - device_t[0]
    elif rate_hz or _header_rate(lay.header_lines):
        rate = rate_hz or _header_rate(lay.header_lines)
        notes.append(f"no time column: times from the sample rate {rate:g} Hz")
        host_t = np.arange(len(table)) / rate
    else:
        raise ExportFormatError(f"{path}: no time column among {lay.names}; pass the sample rate (--rate)")
    sample = table[:, n_col].astype(np.int64) if n_col is not None else np.arange(len(table))
    used: set[str] = set()
    names, units = [], []
    for c in ch_cols:
        base, unit = _unit(lay.names[c])
        names.append(_clean(base, used))
        units.append(unit)
    channels = daq.make_channels(",".join(names), calibration)
    scale = np.ones(len(ch_cols))
    for i, (c, unit) in enumerate(zip(channels, units)):
        u = unit.lower()
        if calibration and c.name in calibration:
            continue
        if u in FORCE_UNITS_N:
            scale[i] = FORCE_UNITS_N[u]
        else:
            notes.append(f"channel {c.name}: unit '{unit or 'none'}' is not a force unit; "
                         "values kept as newtons (give a calibration)")
    forces = daq.calibrate(table[:, ch_cols] * scale, channels)
    return Imported(host_t, sample, device_t, forces, channels, lay, notes)


def _header_rate(header: list[str]) -> float | None:
    """A sample rate written in the header lines ("Sample rate: 1 kHz"), if any."""
    for line in header:
        m = _RATE.search(line)
        if m:
            v = float(m.group(1).replace(",", "."))
            return v * (1e3 if m.group(2) else 1.0) if v > 0 else None
    return None


def _roles(names: list[str]) -> tuple[int | None, int | None, list[int]]:
    t_col = n_col = None
    for i, n in enumerate(names):
        base = _unit(n)[0].lower().strip()
        if t_col is None and base in TIME_WORDS:
            t_col = i
        elif n_col is None and base in COUNTER_WORDS:
            n_col = i
    ch = [i for i in range(len(names)) if i not in (t_col, n_col)]
    if not ch:
        raise ExportFormatError(f"no force channel among the columns {names}")
    return t_col, n_col, ch


def write_capture(imp: Imported, out_csv: str | Path, source: str | Path) -> tuple[Path, Path]:
    """Write the import as a capture CSV and its sidecar; returns both paths."""
    out = Path(out_csv)
    meta_p, _ = daq.sidecar_paths(out)
    cols = daq.columns(imp.channels, imp.device_t_s is not None)
    text = daq.format_rows(imp.host_t_s, imp.sample, imp.device_t_s, imp.forces_N)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(",".join(cols) + "\n" + text)
    tmp.replace(out)
    rb = robot_mod.load()
    lay = imp.layout
    daq.write_json_atomic(meta_p, {
        "schema": daq.SCHEMA, "csv": out.name, "events_csv": None, "columns": cols,
        "imported_from": str(source), "source_header": lay.header_lines,
        "source_columns": lay.names, "delimiter": lay.delimiter, "decimal": lay.decimal,
        "host_clock": "host_t_s = source time column - its first value",
        "channels": [{"name": c.name, "column": c.column, "unit": "N", "gain_N_per_unit": c.gain_N_per_unit,
                      "offset_N": c.offset_N, "tare_N": 0.0} for c in imp.channels],
        "robot_description": {"path": str(rb.path), "sha256": rb.sha256},
        "firmware": None, "gait": {}, "notes": imp.notes, "complete": True,
        "stats": {"rows": int(len(imp.host_t_s))},
    })
    return out, meta_p
