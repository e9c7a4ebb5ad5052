"""The firmware's SYNC_WRITE stream against the host gait reference.

A tripod walk of several cycles on the emulated robot; the goal ticks the
firmware put on the bus, frame by frame, must match hexapod.gait's float
reference (through hexapod.kinematics' tick mapping) within one tick, and
never leave the joint limits.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from hexapod import gait, kinematics, robot

import buslog
from test_motion import wait_state

CYCLES = 3


def reference_ticks(p: gait.GaitParams, frames: int) -> np.ndarray:
    rb = robot.load()
    # The reference stops after the compared frames (which the stop cannot change).
    w = gait.walk(p, stop_at_frame=frames + 1, rb=rb)
    kin = kinematics.Kinematics(rb)
    q = w.joints_deg[:frames + 1]
    ticks, status = kin.joints_to_ticks(np.arange(6)[None, :], q)
    assert (status == kinematics.OK).all()
    return ticks.reshape(len(q), 18)


def align(fw: np.ndarray, ref: np.ndarray, search: int = 10) -> tuple[int, np.ndarray]:
    """Offset k so that fw[k + j] is reference frame j, and the error there."""
    best = None
    n = len(ref)
    for k in range(search):
        if k + n > len(fw):
            break
        err = np.abs(fw[k:k + n] - ref)
        if best is None or err.max() < best[1].max():
            best = (k, err)
    assert best is not None, "firmware stream shorter than the reference"
    return best


@pytest.mark.parametrize("gait_name,period_s", [("tripod", 1.0), ("ripple", 1.5)])
def test_sync_write_stream_matches_the_host_reference(link, tmp_path, gait_name, period_s):
    assert link.cmd(f"gait {gait_name}").ok
    assert link.cmd("stand").ok
    wait_state(link, "standing")
    t0_us = int(link.cmd("status").kv()["t_ms"]) * 1000
    r = link.cmd(f"walk 40 25 {period_s}")  # until stop
    assert r.ok, r.final
    fps = int(r.kv()["frames_per_step"])
    p = gait.GaitParams.defaults(step_length_mm=40.0, step_height_mm=25.0, period_s=period_s, gait=gait_name)
    cycle_frames = fps * gait.GAITS[gait_name][0]
    assert fps == gait.timing(p).frames_per_step
    # Walk CYCLES cycles and one step more, then stop; frames before the stop
    # request are compared. The extra step covers the alignment search: a status
    # that lands right as the last compared step ends must not cut the stream short.
    end = time.monotonic() + 30
    while int(link.cmd("status").kv()["step"]) < CYCLES * gait.GAITS[gait_name][0] + 1:
        assert time.monotonic() < end
        time.sleep(0.05)
    t_stop_us = int(link.cmd("status").kv()["t_ms"]) * 1000
    assert link.cmd("stop").ok
    link.wait_event("# stopped", 30)

    times, ticks = buslog.sync_goals(buslog.read(tmp_path / "bus.log"), buslog.robot_ids())
    fw = ticks[(times > t0_us) & (times < t_stop_us)]
    ref = reference_ticks(p, CYCLES * cycle_frames)
    # The stance the walk starts from is the reference's frame 0.
    assert np.abs(fw[0] - ref[0]).max() <= 1
    first_move = int(np.argmax(np.any(fw != fw[0], axis=1)))
    k, err = align(fw[max(0, first_move - 5):], ref)
    assert len(ref) >= CYCLES * cycle_frames
    assert err.max() <= 1, f"max error {err.max()} ticks at frame {np.unravel_index(err.argmax(), err.shape)}"
    # The comparison covered joints that really moved.
    assert np.ptp(ref, axis=0).max() > 20
    lo, hi = buslog.tick_windows()
    assert (ticks >= lo).all() and (ticks <= hi).all()
