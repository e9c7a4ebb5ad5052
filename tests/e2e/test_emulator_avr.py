"""The emulator's own behaviour that the firmware relies on, checked with small
AVR test programs (tests/e2e/avr/emutest_*.c, built in the avr tree)."""

from __future__ import annotations

import time

import pytest
import serial

from hexapod import emulator as emu_mod
from hexapod import paths


def _run_program(name: str, timeout_s: float = 10.0) -> list[str]:
    elf = paths.build_dir() / "avr" / "tests" / "e2e" / "avr" / f"{name}.elf"
    if not elf.is_file():
        pytest.fail(f"{elf} missing: run `make firmware`")
    with emu_mod.Emulator(elf, fast=True) as emu:
        with serial.Serial(emu.port, 115200, timeout=0.1) as ser:
            ser.write(b"g")  # the program starts on any byte
            buf = b""
            end = time.monotonic() + timeout_s
            while b"done" not in buf and time.monotonic() < end:
                buf += ser.read(256)
    lines = [ln.strip() for ln in buf.decode(errors="replace").splitlines()]
    assert "done" in lines, f"{name} did not finish: {buf!r}"
    return lines


def test_tx_complete_flag_interrupts_when_enabled_late():
    """TXCn already set when TXCIEn is enabled: one interrupt, as on the chip.

    The bus driver enables TXCIE1 after writing the last byte of a packet;
    without this the bus would stay in transmit mode whenever the byte ended
    first, and every servo would look lost."""
    lines = _run_program("emutest_txc")
    assert "txc1 isr=1" in lines, lines
    assert "txc0 isr=1" in lines, lines
