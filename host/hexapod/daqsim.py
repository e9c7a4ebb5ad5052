"""A DAQ on a pseudo-terminal: counter, device time and N channels, one line a sample.

It behaves like a serial DAQ on a UART of ``baud``: at most baud/10 bytes a
second leave it, and a sample that finds its small output FIFO full is
dropped (the counter still advances, so the receiver sees a gap), just as an
overrun loses data on a real port. On request it skips samples (gaps), sends
garbage lines, and disconnects (the pty closes: a reader gets EIO, like an
unplugged USB adapter).

Streaming starts when a reader opens the port (it notices the reader's
termios setting), so a capture started after the simulator loses nothing.

The default signal is ADC counts of foot-force cells during a tripod gait:
each leg carries a third of the robot's weight while its tripod supports and
nothing while it swings (weight from the robot description); ``signal`` may be
any ``f(t_s: ndarray) -> (n, channels)`` in newtons.
"""

from __future__ import annotations

import os
import termios
import threading
import time
import tty
from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import robot as robot_mod

#: The simulated force cell: raw = ZERO_COUNTS + force_N / GAIN_N_PER_COUNT.
GAIN_N_PER_COUNT = 0.01
ZERO_COUNTS = 2048
FIFO_BYTES = 1024
_IDLE_SPEED = termios.B50       # our mark: a reader that opened the port changes it
TICK_S = 0.002


def tripod_forces(period_s: float, weight_N: float, n_channels: int) -> Callable[[np.ndarray], np.ndarray]:
    """Per-channel vertical force of legs 1..n in a tripod gait, smoothed at the switch."""
    legs = np.arange(n_channels)
    tripod = (legs % 2).astype(float)           # 0 for legs 1,3,5 (even index), 1 for 2,4,6

    def f(t: np.ndarray) -> np.ndarray:
        phase = np.sin(2 * np.pi * t / period_s)[:, None]
        share = 0.5 + 0.5 * np.tanh(8 * phase) * np.where(tripod == 0, 1.0, -1.0)
        return weight_N / 3.0 * share
    return f


@dataclass
class SimStats:
    sent: int = 0          #: samples that left the simulator
    dropped: int = 0       #: samples lost to a full FIFO (reader too slow or link too slow)
    skipped: int = 0       #: samples skipped on purpose (gap_every)
    garbage: int = 0       #: garbage lines sent
    pty_full: int = 0      #: writes refused because the reader had not read (it fell behind)


class DaqSim:
    """See the module docstring. ``start()`` returns the pty path; ``stop()`` ends it."""

    def __init__(self, rate_hz: float = 1000.0, channels: int = 6, *, counter: bool = True,
                 device_time: bool = True, baud: int | None = 1_000_000, gap_every: int = 0,
                 gap_len: int = 3, garbage_every: int = 0, disconnect_after_s: float | None = None,
                 count: int | None = None, signal: Callable[[np.ndarray], np.ndarray] | None = None,
                 noise_counts: float = 2.0, wait_for_reader: bool = True, seed: int = 0):
        if not 0 < rate_hz <= 1e6:
            raise ValueError("rate must be in (0, 1e6] Hz")
        if not 1 <= channels <= 64:
            raise ValueError("channels must be 1..64")
        self.rate_hz, self.channels = rate_hz, channels
        self.counter, self.device_time = counter, device_time
        self.bytes_per_s = baud / 10.0 if baud else None
        self.gap_every, self.gap_len, self.garbage_every = gap_every, gap_len, garbage_every
        self.disconnect_after_s, self.count = disconnect_after_s, count
        self.noise_counts, self.wait_for_reader = noise_counts, wait_for_reader
        if signal is None:
            rb = robot_mod.load()
            weight_N = rb.total_mass_kg * float(rb.raw["robot"]["gravity_mps2"])
            signal = tripod_forces(float(rb.raw["gait"]["period_s"]), weight_N, channels)
        self.signal = signal
        self.stats = SimStats()
        self.disconnected = threading.Event()
        self.streaming = threading.Event()
        self.finished = threading.Event()      # ``count`` samples generated
        self._rng = np.random.default_rng(seed)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._master = self._slave = -1
        self.path = ""

    def start(self) -> str:
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        attrs = termios.tcgetattr(self._slave)
        attrs[4] = attrs[5] = _IDLE_SPEED
        termios.tcsetattr(self._slave, termios.TCSANOW, attrs)
        os.set_blocking(self._master, False)
        self.path = os.ttyname(self._slave)
        self._thread = threading.Thread(target=self._run, name="daqsim", daemon=True)
        self._thread.start()
        return self.path

    def _reader_present(self) -> bool:
        return termios.tcgetattr(self._slave)[4] != _IDLE_SPEED

    def _lines(self, first: int, n: int) -> tuple[bytes, int]:
        """Text of samples ``first .. first+n-1`` (minus skipped ones) and how many it holds."""
        k = np.arange(first, first + n)
        if self.gap_every:
            keep = (k % self.gap_every) >= self.gap_len
            self.stats.skipped += int(np.count_nonzero(~keep))
            k = k[keep]
        t_s = k / self.rate_hz
        raw = ZERO_COUNTS + self.signal(t_s) / GAIN_N_PER_COUNT
        raw = np.rint(raw + self._rng.normal(0.0, self.noise_counts, raw.shape))
        cols, fmt = [], []
        if self.counter:
            cols.append(k[:, None]), fmt.append("%d")
        if self.device_time:                    # milliseconds, like millis() with a fraction
            cols.append(t_s[:, None] * 1e3), fmt.append("%.3f")
        cols.append(raw)
        fmt += ["%d"] * self.channels
        line_fmt = ",".join(fmt) + "\n"
        lines = [line_fmt % tuple(r) for r in np.hstack(cols).tolist()]
        if self.garbage_every:
            for j in np.flatnonzero(k % self.garbage_every == self.garbage_every - 1)[::-1]:
                lines.insert(int(j) + 1, self._garbage(lines[int(j)]))
        return "".join(lines).encode("latin-1"), len(k)

    def _garbage(self, good_line: str) -> str:
        """Cycles through what a noisy DAQ link produces."""
        kinds = ["ERR adc overrun\n", "12,,5\n", "\x00\xff#!?\n",
                 good_line[: len(good_line) // 2] + "\n", good_line.strip() + ",7\n"]
        self.stats.garbage += 1
        return kinds[(self.stats.garbage - 1) % len(kinds)]

    def _run(self) -> None:
        while self.wait_for_reader and not self._reader_present():
            if self._stop.wait(0.005):
                return
        self.streaming.set()
        t_start = time.monotonic()
        made = 0                # samples generated (sent, dropped or skipped)
        pending = b""
        budget = 0.0            # bytes the line may carry now
        last = t_start
        while not self._stop.is_set():
            now = time.monotonic()
            if self.disconnect_after_s is not None and now - t_start >= self.disconnect_after_s:
                self._close_fds()
                self.disconnected.set()
                return
            due = int((now - t_start) * self.rate_hz) - made
            if self.count is not None:
                due = min(due, self.count - made)
                if due <= 0 and made >= self.count and not pending:
                    self.finished.set()
            if due > 0:
                chunk, sent_now = self._lines(made, due)
                pending += chunk
                self.stats.sent += sent_now
                made += due
            if self.bytes_per_s:
                # The wire carried bytes_per_s all along, even while this thread slept.
                budget += (now - last) * self.bytes_per_s
            else:
                budget = float(len(pending))
            last = now
            n = min(len(pending), int(budget))
            if n:
                try:
                    w = os.write(self._master, pending[:n])
                except BlockingIOError:
                    w = 0
                    self.stats.pty_full += 1
                except OSError:
                    self.disconnected.set()
                    return
                if 0 < w < n:
                    self.stats.pty_full += 1
                pending = pending[w:]
                budget -= w
            budget = min(budget, float(len(pending)))   # an idle wire banks no time
            if len(pending) > FIFO_BYTES:               # overrun: the newest whole lines are lost
                cut = pending.rfind(b"\n", 0, FIFO_BYTES) + 1
                lost = pending[cut:].count(b"\n")
                pending = pending[:cut]
                self.stats.sent -= lost
                self.stats.dropped += lost
            self._stop.wait(TICK_S)

    def _close_fds(self) -> None:
        for fd in (self._master, self._slave):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self._master = self._slave = -1

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self._close_fds()

    def __enter__(self) -> "DaqSim":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
