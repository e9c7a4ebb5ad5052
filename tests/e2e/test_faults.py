"""Faults: servos that stall, overheat or vanish, low supply, a silent host, a hung firmware."""

from __future__ import annotations

import time

from test_motion import wait_state


def walk(link, cycles=""):
    assert link.cmd("stand").ok
    wait_state(link, "standing")
    assert link.cmd(f"walk 40 25 1.0 {cycles}".strip()).ok


def test_overload_stops_the_gait_and_reports(link, emulator):
    walk(link)
    emulator.inject(5, "overload")
    ev = link.wait_event("# fault overload", 10)
    assert "id=5" in ev
    assert link.cmd("status").kv()["state"] == "fault"
    assert link.cmd("walk 40 25 1").code == 12
    emulator.clear(5)
    assert link.cmd("relax").ok


def test_overheat_stops_the_gait(link, emulator):
    walk(link)
    emulator.inject(9, "overheat")
    assert "id=9" in link.wait_event("# fault overheat", 10)
    assert link.cmd("status").kv()["state"] == "fault"


def test_lost_servo_stops_the_gait(link, emulator):
    walk(link)
    emulator.inject(14, "noreply")
    assert "id=14" in link.wait_event("# fault timeout", 10)
    kv = link.cmd("status").kv()
    assert kv["state"] == "fault" and int(kv["faults"]) >= 1
    assert link.cmd("ping 14").code == 9


def test_late_replies_count_as_a_lost_servo(link, emulator):
    walk(link)
    emulator.inject(7, "late")
    assert "id=7" in link.wait_event("# fault timeout", 10)
    assert link.cmd("status").kv()["state"] == "fault"
    emulator.clear(7)
    assert link.cmd("ping 7").ok


def test_reply_from_the_wrong_id_is_a_bus_error(link, emulator):
    emulator.inject(11, "wrongid")
    r = link.cmd("servo 11")
    assert r.code == 11 and "wrong id" in r.final
    assert "id=11" in link.wait_event("# fault bus", 10)


def test_corrupt_replies_are_a_bus_error(link, emulator):
    emulator.inject(3, "corrupt")
    assert link.cmd("servo 3").code == 11
    assert "id=3" in link.wait_event("# fault bus", 10)
    emulator.clear(3)
    assert link.cmd("servo 3").ok


def test_low_battery_stops_the_walk_and_refuses_a_new_one(link, emulator):
    walk(link)
    emulator.set_voltage_dv(90)  # below the default 9.5 V threshold
    ev = link.wait_event("# fault voltage", 10)
    assert "vbat=9.0" in ev
    link.wait_event("# stopped", 20)
    wait_state(link, "standing")
    r = link.cmd("walk 40 25 1")
    assert r.code == 13 and "9.0" in r.final
    assert link.cmd("set vbat_min_dv 85").ok
    assert link.cmd("walk 40 25 1 1").ok


def test_silent_link_stops_a_streamed_walk(realtime_link):
    link = realtime_link  # host heartbeats are wall-clock timed: real-time pacing
    # A timeout ten heartbeats long: a test process the loaded machine pauses
    # for a few hundred ms between two heartbeats must not look silent.
    assert link.cmd("set link_timeout_ms 1000").ok
    walk(link)
    # Heartbeats keep it walking...
    for _ in range(12):
        time.sleep(0.1)
        link.write(b"?")
    assert link.cmd("status").kv()["state"] == "walking"
    assert not [e for e in link.events if e.startswith("# fault link")]
    # ...silence stops it.
    ev = link.wait_event("# fault link", 5)
    assert int(ev.split("silent_ms=")[1]) >= 1000
    link.wait_event("# stopped", 20)


def test_watchdog_resets_a_hung_firmware_into_halted(link, emulator):
    assert link.cmd("selftest wdt").ok
    boot = link.wait_event("# boot", 10)
    assert "reset=watchdog" in boot
    kv = link.cmd("status").kv()
    assert kv["state"] == "halted"
    assert link.cmd("walk 40 25 1").code == 12
    assert emulator.stats()["wdt_resets"] >= 1
    assert link.cmd("relax").ok


def test_servo_error_bits_are_named(link, emulator):
    emulator.inject(5, "overload")
    r = link.cmd("servo 5")
    assert r.code == 10 and "overload" in r.final
