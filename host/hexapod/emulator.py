"""The emulated robot: the firmware ELF in simavr with 18 virtual AX-12 servos.

Usage::

    from hexapod.emulator import Emulator
    with Emulator(fast=True) as emu:
        port = emu.port            # pseudo-terminal path, open it at 115200
        emu.inject(5, "overload")  # virtual-servo fault
        print(emu.stats())         # emulated time, cycles, stack high water

The emulator program is ``build*/native/emulator/hexapod_emu`` (``make
native``); the ELF is ``build*/avr/hexapod.elf`` (``make firmware``). Both
follow ``$HEXAPOD_BUILD``. The control channel is the program's stdin/stdout
(see emulator/hexapod_emu.c).
"""

from __future__ import annotations

import os
import select
import subprocess
import time
from pathlib import Path

from . import paths


class EmulatorError(RuntimeError):
    """The emulator could not be started or did not answer."""


def emulator_binary() -> Path:
    return paths.native_dir() / "emulator" / "hexapod_emu"


def _parse_kv(line: str) -> dict[str, int]:
    out: dict[str, int] = {}
    for word in line.split()[1:]:
        k, _, v = word.partition("=")
        out[k] = int(v)
    return out


class Emulator:
    """One running emulated robot. Start with :meth:`start` or ``with``."""

    def __init__(self, elf: str | os.PathLike | None = None, *, fast: bool = False,
                 bus_log: str | os.PathLike | None = None, faults: tuple[str, ...] = (),
                 binary: str | os.PathLike | None = None, start_timeout_s: float = 5.0):
        self.elf = Path(elf) if elf else paths.firmware_elf()
        self.binary = Path(binary) if binary else emulator_binary()
        self.fast = fast
        self.bus_log = Path(bus_log) if bus_log else None
        self.faults = tuple(faults)
        self.start_timeout_s = start_timeout_s
        self.proc: subprocess.Popen | None = None
        self.port: str | None = None
        self._buf = b""

    # ---- lifetime --------------------------------------------------------
    def command_line(self) -> list[str]:
        # --quit-on-eof: if this process dies, the emulator goes with it.
        cmd = [str(self.binary), "--fast" if self.fast else "--realtime", "--quit-on-eof"]
        if self.bus_log:
            cmd += ["--bus-log", str(self.bus_log)]
        for f in self.faults:
            cmd += ["--fault", f]
        return cmd + [str(self.elf)]

    def start(self) -> str:
        """Starts the emulator; returns the pseudo-terminal path."""
        for what, p, hint in ((("firmware ELF"), self.elf, "make firmware"),
                              ("emulator", self.binary, "make native")):
            if not p.is_file():
                raise EmulatorError(f"{what} not found at {p} (build it: {hint})")
        self.proc = subprocess.Popen(self.command_line(), stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        line = self._readline(self.start_timeout_s)
        if not line.startswith("pty "):
            err = self._stderr_text()
            self.stop()
            raise EmulatorError(f"emulator did not start: {line!r} {err}")
        self.port = line.split(None, 1)[1]
        return self.port

    def stop(self) -> dict[str, int] | None:
        """Stops the emulator; returns its final statistics when it printed them."""
        if not self.proc:
            return None
        proc, self.proc = self.proc, None
        stats = None
        if proc.poll() is None:
            try:
                proc.stdin.write(b"quit\n")
                proc.stdin.flush()
            except (BrokenPipeError, OSError):
                proc.terminate()
            try:
                out, _ = proc.communicate(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                out, _ = proc.communicate()
        else:
            out, _ = proc.communicate()
        for text in (self._buf + out).decode(errors="replace").splitlines():
            if text.startswith("stats "):
                stats = _parse_kv(text)
        self._buf = b""
        return stats

    def __enter__(self) -> "Emulator":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    @property
    def running(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    # ---- control channel -------------------------------------------------
    def _readline(self, timeout_s: float) -> str:
        assert self.proc and self.proc.stdout
        fd = self.proc.stdout.fileno()
        end = time.monotonic() + timeout_s
        while b"\n" not in self._buf:
            left = end - time.monotonic()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                raise EmulatorError("emulator did not answer in time")
            chunk = os.read(fd, 4096)
            if not chunk:
                raise EmulatorError(f"emulator exited: {self._stderr_text()}")
            self._buf += chunk
        line, _, self._buf = self._buf.partition(b"\n")
        return line.decode(errors="replace")

    def _stderr_text(self) -> str:
        if not self.proc or self.proc.poll() is None:
            return ""
        return self.proc.stderr.read().decode(errors="replace").strip()

    def _control(self, line: str, expect: str) -> str:
        if not self.running:
            raise EmulatorError("emulator is not running")
        self.proc.stdin.write(line.encode() + b"\n")
        self.proc.stdin.flush()
        while True:
            reply = self._readline(5.0)
            if reply.startswith(expect) or reply.startswith("error"):
                break
        if reply.startswith("error"):
            raise EmulatorError(f"emulator refused {line!r}: {reply}")
        return reply

    def stats(self) -> dict[str, int]:
        """Emulated time (t_us), cycles, sleep_cycles, stack_max (bytes), resets ..."""
        return _parse_kv(self._control("stats", "stats "))

    def inject(self, servo_id: int, kind: str) -> None:
        """Makes a virtual servo misbehave (kinds: see emulator/vbus.h)."""
        self._control(f"fault {int(servo_id)} {kind}", "ok fault")

    def clear(self, servo_id: int) -> None:
        self._control(f"clear {int(servo_id)}", "ok clear")

    def set_voltage_dv(self, dv: int) -> None:
        """Supply voltage every virtual servo reports, in 0.1 V."""
        self._control(f"vbat {int(dv)}", "ok vbat")
