"""The capture loop: DAQ samples (and robot events) into CSV files that survive anything.

Rows go to the kernel with one ``os.write`` of whole rows per received chunk
and are fsync'ed at least once a second, so Ctrl-C, a killed process or an
unplugged DAQ leaves ``run.csv`` ending at the last whole row. Next to it:
``run.events.csv`` (robot ``#`` events on the same host clock) and
``run.meta.json`` (calibration, channels, robot description sha256, firmware,
gait parameters, start time; statistics once the run ends).

    cap = Capture("run.csv", make_channels(6), LineFormat(6))
    cap.attach(link)                  # phase events from a Link, optional
    ... cap.feed(bytes_from_daq, clock()) ...
    stats = cap.close("duration")

:func:`run_capture` is the whole loop on a serial port, as ``hexapod capture`` runs it.
"""

from __future__ import annotations

import datetime as _dt
import os
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import serial

from . import daq, robot as robot_mod
from .link import Event, Link, LinkError, clock, open_serial
from .stream import Step, StreamResult, stream_script

FSYNC_EVERY_S = 1.0
#: Pause after a short read so each wake-up handles a batch of lines (CPU);
#: host times are back-dated by the wire time of the bytes behind each line.
BATCH_S = 0.004
EVENT_COLUMNS = "host_t_s,event,step,support,fw_t_ms,text\n"


@dataclass
class CaptureStats:
    rows: int = 0
    gaps: int = 0                  #: places where the sample counter jumped
    lost: int = 0                  #: samples missing at those places
    counter_restarts: int = 0      #: counter went backwards (device reset or wrap)
    malformed: int = 0
    malformed_examples: list[str] = field(default_factory=list)
    events: int = 0
    elapsed_s: float = 0.0
    cpu_s: float = 0.0             #: process CPU time spent while capturing
    ended_by: str = ""

    @property
    def rate_hz(self) -> float:
        return self.rows / self.elapsed_s if self.elapsed_s > 0 else 0.0

    def line(self) -> str:
        return (f"elapsed {self.elapsed_s:7.1f} s | {self.rows} rows | {self.rate_hz:8.1f} Hz | "
                f"gaps {self.gaps} (lost {self.lost}) | malformed {self.malformed} | events {self.events}")


def gait_from_steps(steps: list[Step]) -> dict:
    """Gait parameters a script sets (``gait``, ``walk`` arguments), for the metadata."""
    out: dict = {}
    names = ("length_mm", "height_mm", "period_s", "cycles", "heading_deg", "turn_deg")
    for s in steps:
        if s.command is None:
            continue
        w = s.command.split()
        if w[0] == "gait" and len(w) == 2:
            out["gait"] = w[1]
        elif w[0] == "walk":
            try:
                out["walks"] = out.get("walks", []) + [dict(zip(names, map(float, w[1:])))]
            except ValueError:
                pass
    return out


class Capture:
    """Writes one run: see the module docstring."""

    def __init__(self, out_csv: str | os.PathLike, channels: list[daq.Channel], fmt: daq.LineFormat,
                 *, baud: int | None = None, tare_s: float | None = None,
                 meta: dict | None = None, robot_path: str | None = None):
        if len(channels) != fmt.n_channels:
            raise ValueError(f"{len(channels)} channels named for a {fmt.n_channels}-channel format")
        if tare_s is not None and not tare_s > 0:
            raise ValueError("tare duration must be > 0 s")
        self.out = Path(out_csv)
        self.meta_path, self.events_path = daq.sidecar_paths(self.out)
        self.channels, self.fmt, self.tare_s = channels, fmt, tare_s
        self.parser = daq.LineParser(fmt, byte_time_s=10.0 / baud if baud else 0.0)
        self.stats = CaptureStats()
        self.t0 = clock()
        self._cpu0 = time.process_time()
        self._tare_N: np.ndarray | None = None
        self._held: list[daq.Block] = []       # rows of the tare window, written once it is known
        self._first_t: float | None = None
        self._last_counter: int | None = None
        self._next_sample = 0
        self._last_sync = self.t0
        self._ev_lock = threading.Lock()
        self._unsubs: list[Callable[[], None]] = []
        rb = robot_mod.load(robot_path)
        self.meta = {
            "schema": daq.SCHEMA,
            "csv": self.out.name,
            "events_csv": self.events_path.name,
            "columns": daq.columns(channels, fmt.device_time),
            "start_time_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="milliseconds"),
            "host_clock": "host_t_s = time.monotonic() - t0, rows and events alike",
            "channels": [{"name": c.name, "column": c.column, "unit": "N", "gain_N_per_unit": c.gain_N_per_unit,
                          "offset_N": c.offset_N, "tare_N": 0.0} for c in channels],
            "daq": {"baud": baud, "format": asdict(fmt),
                    "sample_source": "device counter" if fmt.counter else "host row index"},
            "tare_s": tare_s,
            "robot_description": {"path": str(rb.path), "sha256": rb.sha256},
            "firmware": None,
            "gait": {},
            "complete": False,
        }
        self.meta.update(meta or {})
        self._fd = os.open(self.out, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.write(self._fd, (",".join(self.meta["columns"]) + "\n").encode())
        self._ev_fd = os.open(self.events_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.write(self._ev_fd, EVENT_COLUMNS.encode())
        self.write_meta()

    # --- robot side ------------------------------------------------------
    def attach(self, link: Link) -> None:
        """Record ``link``'s events and its firmware identity."""
        if link.identity:
            self.meta["firmware"] = asdict(link.identity)
            self.meta["firmware"]["port"] = link.port
            self.write_meta()
        self._unsubs.append(link.subscribe(self.record_event))

    def record_event(self, ev: Event) -> None:
        f = ev.fields
        text = ev.text.replace('"', "'")
        row = (f"{ev.host_t_s - self.t0:.6f},{ev.kind},{f.get('step', '')},{f.get('support', '')},"
               f"{f.get('t_ms', '')},\"{text}\"\n")
        with self._ev_lock:
            if self._ev_fd is not None:
                os.write(self._ev_fd, row.encode())
                self.stats.events += 1

    def note(self, key: str, value) -> None:
        """Add to the metadata (for example ``gait``) and rewrite the sidecar."""
        self.meta[key] = value
        self.write_meta()

    # --- DAQ side --------------------------------------------------------
    def feed(self, data: bytes, t_now: float) -> int:
        """Parse a received chunk and write its rows; returns the rows it held."""
        blk = self.parser.feed(data, t_now)
        self._count_bad(blk.n_malformed, blk.malformed_examples)
        n = len(blk)
        if n:
            self._count_gaps(blk)
            if self._first_t is None:
                self._first_t = float(blk.host_t_s[0])
            if self.tare_s is not None and self._tare_N is None:
                self._held.append(blk)
                if blk.host_t_s[-1] - self._first_t >= self.tare_s:
                    self._finish_tare()
            else:
                self._write_block(blk)
        self.stats.elapsed_s = t_now - self.t0
        if t_now - self._last_sync >= FSYNC_EVERY_S:
            os.fsync(self._fd)
            self._last_sync = t_now
        return n

    def _count_bad(self, n: int, examples: list[bytes]) -> None:
        self.stats.malformed += n
        room = 5 - len(self.stats.malformed_examples)
        if room > 0:
            self.stats.malformed_examples += [e.decode("ascii", "replace") for e in examples[:room]]

    def _count_gaps(self, blk: daq.Block) -> None:
        if blk.counter is None:
            return
        c = blk.counter
        prev = np.r_[c[0] - 1 if self._last_counter is None else self._last_counter, c[:-1]]
        d = c - prev
        self.stats.gaps += int(np.count_nonzero(d > 1))
        self.stats.lost += int(np.sum(d[d > 1] - 1))
        self.stats.counter_restarts += int(np.count_nonzero(d <= 0))
        self._last_counter = int(c[-1])

    def _finish_tare(self) -> None:
        raw = np.vstack([b.raw for b in self._held])
        t = np.concatenate([b.host_t_s for b in self._held])
        window = raw[t - self._first_t <= self.tare_s]
        self._tare_N = -daq.calibrate(window, self.channels).mean(axis=0)
        for ch, tare in zip(self.meta["channels"], self._tare_N):
            ch["tare_N"] = float(tare)
        self.meta["tare_samples"] = int(len(window))
        held, self._held = self._held, []
        for b in held:
            self._write_block(b)
        self.write_meta()

    def _write_block(self, blk: daq.Block) -> None:
        n = len(blk)
        if blk.counter is not None:
            sample = blk.counter
        else:
            sample = np.arange(self._next_sample, self._next_sample + n)
            self._next_sample += n
        forces = daq.calibrate(blk.raw, self.channels, self._tare_N)
        text = daq.format_rows(blk.host_t_s - self.t0, sample, blk.device_t_s, forces)
        os.write(self._fd, text.encode())
        self.stats.rows += n

    # --- end -------------------------------------------------------------
    def write_meta(self) -> None:
        daq.write_json_atomic(self.meta_path, self.meta)

    def close(self, ended_by: str) -> CaptureStats:
        """Write what is held, count a cut-off last line, finish the sidecar."""
        if self._fd is None:
            return self.stats
        for u in self._unsubs:
            u()
        self._count_bad(self.parser.flush(), [b"(partial last line)"])
        if self._held:
            self._finish_tare()
        self.stats.ended_by = ended_by
        self.stats.elapsed_s = clock() - self.t0
        self.stats.cpu_s = time.process_time() - self._cpu0
        os.fsync(self._fd)
        os.close(self._fd)
        self._fd = None
        with self._ev_lock:
            os.fsync(self._ev_fd)
            os.close(self._ev_fd)
            self._ev_fd = None
        self.meta["stats"] = dict(asdict(self.stats), rate_hz=self.stats.rate_hz)
        self.meta["complete"] = True
        self.write_meta()
        return self.stats


class DaqDisconnected(Exception):
    pass


def run_capture(daq_port: str, out_csv: str | os.PathLike, *, channels: list[daq.Channel],
                fmt: daq.LineFormat, baud: int = 115200, duration_s: float | None = None,
                tare_s: float | None = None, link: Link | None = None,
                steps: list[Step] | None = None, tail_s: float = 1.0,
                display: Callable[[CaptureStats], None] | None = None, display_every_s: float = 0.5,
                stop: threading.Event | None = None, meta: dict | None = None,
                robot_path: str | None = None) -> tuple[CaptureStats, StreamResult | None]:
    """Capture from ``daq_port`` until ``duration_s``, ``stop``, the script's end + ``tail_s``,
    a disconnect (``ended_by='disconnected'``) or Ctrl-C (re-raised after the files are closed).
    """
    if duration_s is not None and not duration_s > 0:
        raise ValueError("duration must be > 0 s")
    if steps and link is None:
        raise ValueError("a script needs the robot link (--robot)")
    ser = open_serial(daq_port, baud, timeout_s=0.05)
    try:
        cap = Capture(out_csv, channels, fmt, baud=baud, tare_s=tare_s, meta=meta, robot_path=robot_path)
    except BaseException:
        ser.close()
        raise
    result: dict = {}
    if link is not None:
        cap.attach(link)
        cap.note("robot_state", _robot_state(link))
    if steps:
        cap.note("gait", gait_from_steps(steps))

        def run_script():
            try:
                result["res"] = stream_script(link, steps)
            except LinkError as exc:
                result["err"] = exc
            result["end_t"] = clock()
        threading.Thread(target=run_script, name="capture-script", daemon=True).start()
    ended_by, last_show = "stopped", clock()
    try:
        while True:
            try:
                data = ser.read(max(1, min(ser.in_waiting, 1 << 16)))
            except (serial.SerialException, OSError, TypeError) as exc:
                cap.meta["disconnect"] = str(exc)
                ended_by = "disconnected"
                break
            now = clock()
            if data:
                cap.feed(data, now)
                if len(data) < 4096:
                    time.sleep(BATCH_S)
            if display and now - last_show >= display_every_s:
                cap.stats.elapsed_s = now - cap.t0
                display(cap.stats)
                last_show = now
            if duration_s is not None and now - cap.t0 >= duration_s:
                ended_by = "duration"
                break
            if stop is not None and stop.is_set():
                break
            if "end_t" in result and duration_s is None and now - result["end_t"] >= tail_s:
                ended_by = "script done"
                break
    except KeyboardInterrupt:
        ended_by = "interrupted"
        if steps:                              # we drove the robot: it must not walk on without us
            try:
                link.halt(0.5)
            except LinkError:
                pass
        raise
    finally:
        stats = cap.close(ended_by)
        try:
            ser.close()
        except (serial.SerialException, OSError):
            pass
    if "err" in result:
        raise result["err"]
    return stats, result.get("res")


def _robot_state(link: Link) -> dict:
    """``status`` and ``get`` at the start of the run, for the metadata."""
    out: dict = {}
    try:
        st = link.command("status")
        out["status"] = st.fields if st.ok else st.line
        got = link.command("get")
        if got.ok:
            out["settings"] = dict(l.strip().split("=", 1) for l in got.info if "=" in l)
    except LinkError as exc:
        out["error"] = str(exc)
    return out
