"""Fixtures for end-to-end tests: the real firmware ELF in the emulator.

The emulator runs in fast mode; timeouts are in wall seconds and generous,
since emulated time runs faster than the wall clock.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import pytest
import serial

from hexapod import emulator as emu_mod
from hexapod import paths


@dataclass
class Reply:
    final: str
    info: list[str] = field(default_factory=list)
    events: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.final.startswith("ok")

    @property
    def code(self) -> int | None:
        """Error code of an `error <code>: ...` line."""
        if not self.final.startswith("error "):
            return None
        return int(self.final.split()[1].rstrip(":"))

    def kv(self) -> dict[str, str]:
        return dict(w.split("=", 1) for w in self.final.split()[1:] if "=" in w)


class Link:
    """Line-level host link to the emulated robot (test helper)."""

    def __init__(self, port: str):
        self.ser = serial.Serial(port, 115200, timeout=0.05)
        self._buf = b""
        self.events: list[str] = []

    def close(self) -> None:
        self.ser.close()

    def write(self, data: bytes) -> None:
        self.ser.write(data)

    def readline(self, timeout_s: float = 5.0) -> str | None:
        end = time.monotonic() + timeout_s
        while b"\n" not in self._buf:
            if time.monotonic() > end:
                return None
            self._buf += self.ser.read(256)
        line, _, self._buf = self._buf.partition(b"\n")
        return line.decode(errors="replace").rstrip("\r")

    def reply(self, timeout_s: float = 5.0) -> Reply:
        r = Reply("")
        while True:
            line = self.readline(timeout_s)
            if line is None:
                raise TimeoutError(f"no final line; info={r.info} events={r.events}")
            if line.startswith("#"):
                r.events.append(line)
                self.events.append(line)
            elif line.startswith("ok") or line.startswith("error "):
                r.final = line
                return r
            else:
                r.info.append(line)

    def cmd(self, line: str, timeout_s: float = 5.0, eol: bytes = b"\n") -> Reply:
        self.write(line.encode() + eol)
        return self.reply(timeout_s)

    def wait_event(self, prefix: str, timeout_s: float = 10.0) -> str:
        end = time.monotonic() + timeout_s
        for e in self.events:
            if e.startswith(prefix):
                self.events.remove(e)
                return e
        while time.monotonic() < end:
            line = self.readline(max(0.01, end - time.monotonic()))
            if line is None:
                break
            if line.startswith(prefix):
                return line
            if line.startswith("#"):
                self.events.append(line)
        raise TimeoutError(f"no event {prefix!r}; seen {self.events}")

    def sync(self) -> None:
        """Waits until the firmware answers (it boots while the port opens)."""
        end = time.monotonic() + 10.0
        while time.monotonic() < end:
            self.ser.reset_input_buffer()
            self._buf = b""
            self.write(b"version\n")
            try:
                if self.reply(1.0).ok:
                    self.events.clear()  # the boot event belongs to no test
                    return
            except TimeoutError:
                continue
        raise TimeoutError("firmware does not answer")


def _need_builds() -> None:
    for p, hint in ((paths.firmware_elf(), "make firmware"), (emu_mod.emulator_binary(), "make native")):
        if not p.is_file():
            pytest.fail(f"{p} missing: run `{hint}` (HEXAPOD_BUILD={paths.build_dir()})")


@pytest.fixture
def emulator(tmp_path):
    """A fresh emulated robot in fast mode, logging its bus to tmp_path/bus.log."""
    _need_builds()
    emu = emu_mod.Emulator(fast=True, bus_log=tmp_path / "bus.log")
    emu.start()
    yield emu
    emu.stop()


@pytest.fixture
def link(emulator):
    lk = Link(emulator.port)
    lk.sync()
    yield lk
    lk.close()


@pytest.fixture
def realtime_link(tmp_path):
    """A link to an emulator paced to the wall clock (for host-side timing)."""
    _need_builds()
    with emu_mod.Emulator(fast=False, bus_log=tmp_path / "bus.log") as emu:
        lk = Link(emu.port)
        lk.sync()
        yield lk
        lk.close()
