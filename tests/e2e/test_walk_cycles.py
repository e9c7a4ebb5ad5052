"""`walk ... <cycles>`: what a number of cycles means on the robot
(shared/protocol.md): each extra cycle adds exactly one gait cycle of steps
and of time, and the firmware makes as many steps as the host reference."""

from __future__ import annotations

from hexapod import gait as gait_mod
from hexapod import robot as robot_mod

from test_motion import wait_state


def _walk_phases(link, cycles: int) -> list[tuple[int, int]]:
    """(step, t_ms) of each phase event of `walk 40 25 1.0 <cycles>`."""
    link.events.clear()
    r = link.cmd(f"walk 40 25 1.0 {cycles}")
    assert r.ok, r.final
    link.wait_event("# stopped", 30)
    wait_state(link, "standing")
    phases = [e for e in link.events if e.startswith("# phase")]
    return [(int(e.split("step=")[1].split()[0]), int(e.split("t_ms=")[1])) for e in phases]


def _host_steps(gait: str, cycles: int) -> tuple[int, int]:
    """Steps of the host reference for the same walk, and frames per cycle."""
    rb = robot_mod.load()
    p = gait_mod.GaitParams.defaults(rb, step_length_mm=40.0, step_height_mm=25.0, period_s=1.0, gait=gait)
    t = gait_mod.timing(p, rb)
    w = gait_mod.walk(p, stop_at_frame=cycles * t.cycle_frames + 1, rb=rb)
    return len(w.events), t.cycle_frames


def test_each_cycle_adds_one_gait_cycle_of_steps_and_time(link):
    assert link.cmd("stand").ok
    wait_state(link, "standing")
    frame_ms = 1000 // int(link.cmd("get frame_hz").info[0].split("=")[1])
    for gait, steps_per_cycle in (("tripod", 2), ("ripple", 6)):
        assert link.cmd(f"gait {gait}").ok
        one, two = _walk_phases(link, 1), _walk_phases(link, 2)
        host_one, cycle_frames = _host_steps(gait, 1)
        host_two, _ = _host_steps(gait, 2)
        # Steps are numbered from 1 within a walk, one phase event each.
        assert [s for s, _ in one] == list(range(1, len(one) + 1))
        assert len(two) - len(one) == steps_per_cycle
        assert (len(one), len(two)) == (host_one, host_two)
        span = lambda ph: ph[-1][1] - ph[0][1]  # noqa: E731
        assert abs(span(two) - span(one) - cycle_frames * frame_ms) <= frame_ms
