"""The gait checks of `walk` and `gait` (tens of ms on the AVR) run in pieces
between control frames: the SYNC_WRITE period holds across a walk start, a
new walk while walking and a gait change, on the real ELF in the emulator."""

from __future__ import annotations

import numpy as np

import buslog
from test_motion import wait_emulated_ms, wait_state

PERIOD_US = 20_000  # 50 Hz, the default frame rate


def sync_times_us(tmp_path):
    times, _ = buslog.sync_goals(buslog.read(tmp_path / "bus.log"), buslog.robot_ids())
    return times


def test_frame_period_holds_across_walk_start_and_changes(link, tmp_path):
    assert link.cmd("stand").ok
    wait_state(link, "standing")
    # Standing with torque on, the frame sends the held goals every tick: the
    # window below starts before the walk's checks.
    t_from_us = int(link.cmd("status").kv()["t_ms"]) * 1000
    link.cmd("stats")  # restarts the counting window
    r = link.cmd("walk 40 25 1.0 0")
    assert r.ok, r.final
    assert float(r.kv()["margin"]) > 0
    wait_emulated_ms(link, 500)
    r = link.cmd("walk 30 20 1.2 0")  # new parameters while walking
    assert r.ok, r.final
    wait_emulated_ms(link, 500)
    # Wave has the most stability samples of the three.
    assert link.cmd("gait wave").final == "ok gait=wave"
    wait_emulated_ms(link, 500)
    assert link.cmd("stop").ok
    link.wait_event("# stopped", 30)
    times = sync_times_us(tmp_path)
    period = np.diff(times[times > t_from_us])
    assert len(period) > 60
    assert np.median(period) == PERIOD_US
    # A piece of a check (about one IK) or a health READ running at the tick
    # delays the packet by well under a millisecond; a whole check would skip
    # frames.
    assert np.abs(period - PERIOD_US).max() <= 1000, (period.min(), period.max())
    st = link.cmd("stats").kv()
    assert st["overruns"] == "0", st


def test_refused_walk_and_gait_change_keep_the_period_and_change_nothing(link, tmp_path):
    assert link.cmd("stand").ok
    wait_state(link, "standing")
    t_from_us = int(link.cmd("status").kv()["t_ms"]) * 1000
    # A step so high the knee leaves its range: refused after the reach
    # pieces, before anything moves, with the same code as before.
    assert link.cmd("walk 40 100 1").code == 6
    assert link.cmd("status").kv()["state"] == "standing"
    r = link.cmd("walk 40 25 1.0 0")
    assert r.ok, r.final
    wait_emulated_ms(link, 300)
    assert link.cmd("walk 40 100 1").code == 6  # refused while walking: the walk goes on
    kv = link.cmd("status").kv()
    assert kv["state"] == "walking" and kv["gait"] == "tripod"
    assert link.cmd("stop").ok
    link.wait_event("# stopped", 30)
    times = sync_times_us(tmp_path)
    period = np.diff(times[times > t_from_us])
    assert np.abs(period - PERIOD_US).max() <= 1000, (period.min(), period.max())
