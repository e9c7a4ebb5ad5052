"""`hexapod emulate`: prints the pty, serves it, stops cleanly; bad options refused."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import serial

from conftest import _need_builds

HEXAPOD = [sys.executable, "-m", "hexapod.cli", "emulate"]


def test_emulate_prints_a_working_port_and_stops(tmp_path):
    _need_builds()
    log = tmp_path / "bus.log"
    p = subprocess.Popen(HEXAPOD + ["--fast", "--bus-log", str(log), "--duration", "3",
                                    "--link", str(tmp_path / "robot")],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        port = p.stdout.readline().strip()
        assert port.startswith("/dev/pts/")
        assert os.path.realpath(tmp_path / "robot") == port
        with serial.Serial(port, 115200, timeout=2) as s:
            time.sleep(0.2)
            s.reset_input_buffer()
            s.write(b"version\r")
            assert s.readline().startswith(b"ok fw=hexapod-fw")
        assert p.wait(10) == 0
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert " tx FF FF " in log.read_text()
    assert not (tmp_path / "robot").exists()  # the symlink is removed again
    assert "stack high water" in p.stderr.read()


def test_emulate_refuses_a_bad_fault_before_starting():
    r = subprocess.run(HEXAPOD + ["--fault", "5:explode"], capture_output=True, text=True, timeout=10)
    assert r.returncode == 2
    assert "explode" in r.stderr and r.stdout == ""


def test_realtime_pacing_tracks_the_wall_clock_and_fast_runs_ahead():
    _need_builds()
    from hexapod.emulator import Emulator

    rates = {}
    for fast in (False, True):
        with Emulator(fast=fast) as emu:
            w0, t0 = time.monotonic(), emu.stats()["t_us"]
            time.sleep(1.0)
            w1, t1 = time.monotonic(), emu.stats()["t_us"]
        rates[fast] = (t1 - t0) / 1e6 / (w1 - w0)
    assert 0.9 <= rates[False] <= 1.1, rates
    assert rates[True] > 2 * rates[False], rates
