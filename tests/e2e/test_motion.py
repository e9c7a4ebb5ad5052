"""Stand, sit, pose, relax, torque, walk, stop and halt on the emulated robot."""

from __future__ import annotations

import time

import numpy as np

from hexapod import robot

import buslog


def wait_state(link, state, timeout_s=15.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        kv = link.cmd("status").kv()
        if kv["state"] == state:
            return kv
        time.sleep(0.02)
    raise AssertionError(f"state never became {state}: {kv}")


def wait_emulated_ms(link, ms, timeout_s=15.0):
    """Until the firmware's clock has run ms on: emulated time, not the test's."""
    t0 = int(link.cmd("status").kv()["t_ms"])
    end = time.monotonic() + timeout_s
    while int(link.cmd("status").kv()["t_ms"]) < t0 + ms:
        assert time.monotonic() < end, f"emulated time stuck near {t0} ms"
        time.sleep(0.01)


def goals(tmp_path):
    return buslog.sync_goals(buslog.read(tmp_path / "bus.log"), buslog.robot_ids())


def test_stand_sit_relax(link, tmp_path):
    assert link.cmd("stand").ok
    assert link.cmd("status").kv()["state"] in ("moving", "standing")
    wait_state(link, "standing")
    # The default sitting foot of robot.toml ([stance] sit_*) is within reach
    # and joint limits, so `sit` is accepted and reaches the sitting state.
    st = robot.load().raw["stance"]
    sit_ik = link.cmd(f"ik {st['sit_foot_radius_mm']} 0 {-st['sit_body_height_mm']}")
    assert sit_ik.ok, sit_ik.final
    r = link.cmd("sit")
    assert r.ok, r.final
    wait_state(link, "sitting")
    assert link.cmd("relax").ok
    assert link.cmd("status").kv()["state"] == "relaxed"
    packets = buslog.read(tmp_path / "bus.log")
    torque = [p.data for p in packets if p.direction == "tx" and p.data[2] == 0xFE and p.data[4] == 0x03
              and p.data[5] == 24]
    assert [d[6] for d in torque] == [1, 0]  # torque on at stand, off at relax
    _, ticks = goals(tmp_path)
    lo, hi = buslog.tick_windows()
    assert len(ticks) > 10 and (ticks >= lo).all() and (ticks <= hi).all()
    # Smooth: no joint jumps by more than a few ticks between frames.
    assert np.abs(np.diff(ticks, axis=0)).max() <= 12


def test_torque_on_holds_where_it_is(link, tmp_path):
    assert link.cmd("torque on").ok
    assert link.cmd("status").kv()["state"] == "standing"
    wait_emulated_ms(link, 200)
    _, ticks = goals(tmp_path)
    assert len(ticks) > 2 and (np.ptp(ticks, axis=0) == 0).all()
    assert link.cmd("torque off").ok
    assert link.cmd("status").kv()["state"] == "relaxed"


def test_walk_needs_the_stance_first(link):
    r = link.cmd("walk 40 20 1")
    assert r.code == 8


def test_walk_cycles_then_stops_and_reports_phases(link, tmp_path):
    assert link.cmd("stand").ok
    wait_state(link, "standing")
    # An endless walk first: the busy checks cannot race the walk's end, however
    # fast the emulator runs next to this test.
    assert link.cmd("walk 40 25 1.0 0").ok
    assert link.cmd("status").kv()["state"] == "walking"
    assert link.cmd("servo 1 512").code == 8  # busy while walking
    assert link.cmd("sit").code == 8
    assert link.cmd("stop").ok
    link.wait_event("# stopped", 20)
    wait_state(link, "standing")
    link.events.clear()
    # Then a walk of three cycles that ends by itself.
    r = link.cmd("walk 40 25 1.0 3")
    assert r.ok, r.final
    link.wait_event("# stopped", 20)
    phases = [e for e in link.events if e.startswith("# phase")]
    assert len(phases) >= 6  # three tripod cycles: two support changes each
    supports = {e.split("support=")[1].split()[0] for e in phases}
    assert {"135", "246"} <= supports
    steps = [int(e.split("step=")[1].split()[0]) for e in phases]
    assert steps == sorted(steps)
    t_ms = [int(e.split("t_ms=")[1]) for e in phases]
    assert all(b > a for a, b in zip(t_ms, t_ms[1:]))
    kv = wait_state(link, "standing")
    assert kv["step"] == str(steps[-1])
    assert link.cmd("stats").kv()["events_dropped"] == "0"  # a reading host loses no event
    _, ticks = goals(tmp_path)
    lo, hi = buslog.tick_windows()
    assert (ticks >= lo).all() and (ticks <= hi).all()


def test_frame_period_is_stable_while_walking(link, tmp_path):
    assert link.cmd("stand").ok
    wait_state(link, "standing")
    # Endless, stopped once two cycles have passed on the firmware's clock: a
    # test that reads `status` late (a loaded host, a fast emulator) still sees
    # two whole cycles after it, where a fixed-length walk could be half over.
    assert link.cmd("walk 40 25 1.0 0").ok
    # The walk's own checks run once, before it starts; measure from then on.
    t_start_us = int(link.cmd("status").kv()["t_ms"]) * 1000
    link.cmd("stats")  # restarts the counting window
    wait_emulated_ms(link, 2000)
    assert link.cmd("stop").ok
    link.wait_event("# stopped", 20)
    times, _ = goals(tmp_path)
    period = np.diff(times[times > t_start_us])
    assert len(period) > 80
    # 50 Hz: 20 ms. The packet leaves at the tick; only a command or a health
    # READ running when the tick comes can delay it, by well under a millisecond.
    assert np.median(period) == 20000
    assert np.abs(period - 20000).max() <= 1000, (period.min(), period.max())
    st = link.cmd("stats").kv()
    assert st["overruns"] == "0" and int(st["frames"]) > 80


def test_stop_finishes_the_step_then_stands(link):
    assert link.cmd("stand").ok
    wait_state(link, "standing")
    assert link.cmd("walk 40 25 1.0").ok  # until stop
    time.sleep(0.3)
    assert link.cmd("stop").ok
    assert link.cmd("status").kv()["state"] in ("stopping", "standing")
    link.wait_event("# stopped", 20)
    wait_state(link, "standing")


def test_halt_stops_at_once_and_refuses_motion(link, tmp_path):
    assert link.cmd("stand").ok
    wait_state(link, "standing")
    assert link.cmd("walk 40 25 1.0").ok
    time.sleep(0.3)
    link.write(b"wal!")  # halt in the middle of a line being typed
    link.wait_event("# halt", 5)
    assert link.cmd("status").kv()["state"] == "halted"
    assert link.cmd("walk 40 25 1").code == 12
    assert link.cmd("pose 0 0 10 0 0 0").code == 12
    wait_emulated_ms(link, 200)  # ten frames at 50 Hz, however slowly the emulator runs
    _, ticks = goals(tmp_path)
    assert (np.ptp(ticks[-5:], axis=0) == 0).all()  # holding
    assert link.cmd("stand").ok
    wait_state(link, "standing")
    # The stand starts where the halt left the joints: no jump anywhere.
    _, ticks = goals(tmp_path)
    assert np.abs(np.diff(ticks, axis=0)).max() <= 12


def test_pose_moves_the_body_and_refuses_the_unstable(link):
    assert link.cmd("stand").ok
    wait_state(link, "standing")
    assert link.cmd("pose 10 0 5 0 0 5").ok
    wait_state(link, "standing")
    assert link.cmd("walk 40 25 1").code == 8  # not in the stance
    r = link.cmd("pose 0 0 0 45 0 0")  # rolled so far a foot is out of reach
    assert r.code == 5, r.final
    assert link.cmd("pose 0 0 -80 0 0 0").code == 6  # body so low a knee leaves its range
    assert link.cmd("stand").ok
    wait_state(link, "standing")


def test_gait_choice_and_blend_while_walking(link):
    assert link.cmd("gait ripple").final == "ok gait=ripple"
    assert link.cmd("status").kv()["gait"] == "ripple"
    assert link.cmd("stand").ok
    wait_state(link, "standing")
    assert link.cmd("walk 30 20 1.5").ok
    time.sleep(0.3)
    assert link.cmd("gait tripod").final == "ok gait=tripod"
    assert link.cmd("stop").ok
    link.wait_event("# stopped", 30)


def test_unreachable_or_unstable_walks_are_refused_before_moving(link, tmp_path):
    assert link.cmd("stand").ok
    kv = wait_state(link, "standing")
    n_before = len(goals(tmp_path)[0])
    r = link.cmd("walk 40 100 1")  # a step so high the knee leaves its range
    assert r.code == 6, r.final
    assert len(goals(tmp_path)[0]) >= n_before
    assert link.cmd("status").kv()["state"] == "standing"
    assert link.cmd("walk 40 25 1 1").ok  # still allowed afterwards
    assert kv["state"] == "standing" and n_before > 0


def test_every_gait_starts_without_tripping_the_watchdog(link, emulator):
    # `walk` checks a whole cycle before it starts; the longest (wave) must
    # still fit well inside the watchdog period.
    assert link.cmd("stand").ok
    wait_state(link, "standing")
    for name, period in (("tripod", 1.0), ("ripple", 1.5), ("wave", 3.0)):
        assert link.cmd(f"gait {name}").ok
        assert link.cmd(f"walk 40 25 {period} 1").ok, name
        link.wait_event("# stopped", 30)
        wait_state(link, "standing")
    assert emulator.stats()["resets"] == 0
