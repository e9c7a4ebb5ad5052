"""Every command of shared/protocol.md and every error, on the real ELF in the emulator."""

from __future__ import annotations

import re

import numpy as np
import pytest

from hexapod import robot

import buslog

PROTOCOL_COMMANDS = ["help", "version", "status", "stand", "sit", "relax", "torque", "gait", "walk", "stop",
                     "pose", "ik", "fk", "servo", "ping", "scan", "get", "set", "save", "defaults"]


def test_help_lists_every_command(link):
    r = link.cmd("help")
    assert r.ok
    words = {line.split()[0].rstrip(":") for line in r.info}
    assert set(PROTOCOL_COMMANDS) <= words
    assert all(line.startswith("  ") for line in r.info)


@pytest.mark.parametrize("eol", [b"\n", b"\r\n", b"\r"])
def test_every_line_ending_works(link, eol):
    assert link.cmd("version", eol=eol).ok
    assert link.cmd("status", eol=eol).final.startswith("ok state=")


def test_status_fields(link):
    kv = link.cmd("status").kv()
    assert kv["state"] == "relaxed"
    assert kv["gait"] == "tripod"
    assert kv["frame_hz"] == str(robot.load().raw["gait"]["frame_rate_hz"])
    assert int(kv["t_ms"]) > 0
    assert re.fullmatch(r"\d+\.\d", kv["vbat"])
    assert kv["faults"] == "0"


def test_realtime_status_is_an_event(link):
    link.write(b"?")
    ev = link.wait_event("# status", 5)
    assert "state=relaxed" in ev


def test_unknown_command(link):
    r = link.cmd("dance")
    assert r.code == 1 and "dance" in r.final


def test_line_too_long_is_discarded_whole(link):
    r = link.cmd("version " + "x" * 70)
    assert r.code == 4
    assert link.cmd("version").ok  # the next line is clean


def test_exactly_one_final_line_each_when_streamed(link):
    lines = ["version", "status", "bogus", "ik 130 0 -90", "fk 0 0 90", "get frame_hz"]
    link.write(b"".join(l.encode() + b"\n" for l in lines))
    finals = [link.reply(5).final for _ in lines]
    assert [f.split()[0] for f in finals] == ["ok", "ok", "error", "ok", "ok", "ok"]
    assert link.readline(0.3) is None  # nothing more


@pytest.mark.parametrize("line,code", [
    ("walk", 2), ("walk 40 20", 2), ("walk forty 20 1", 2), ("walk 40 20 1 2 3 4 5", 2),
    ("walk 40 20 0.1", 3), ("walk 40 0 1", 3), ("walk 40 20 1 1.5", 2),
    ("pose 0 0 0 0 0", 2), ("pose 0 0 0 0 0 90", 3),
    ("ik 1 2", 2), ("ik a b c", 2), ("fk 0 0 400", 3),
    ("servo", 2), ("servo 300", 3), ("servo 1 2000", 3), ("servo 1 x", 2), ("servo 99 512", 3),
    ("ping", 2), ("ping 254", 3), ("ping -1", 3),
    ("torque", 2), ("torque maybe", 2), ("gait hop", 2),
    ("set frame_hz", 2), ("set frame_hz 75", 3), ("set events 2", 3), ("set nothing 1", 2),
    ("set vbat_min_dv 9.5", 2), ("get nothing", 2),
    ("selftest", 2), ("selftest fire", 2),
    ("version extra", 2),
])
def test_argument_errors(link, line, code):
    r = link.cmd(line)
    assert r.code == code, r.final
    assert len(r.final) > len(f"error {code}: ")  # a message, not just a code
    assert link.cmd("status").kv()["state"] == "relaxed"  # nothing moved


def test_ik_and_fk_are_inverse_and_move_nothing(link, emulator, tmp_path):
    r = link.cmd("ik 150 20 -90")
    assert r.ok
    q = r.kv()
    f = link.cmd(f"fk {q['t1']} {q['t2']} {q['t3']}").kv()
    assert abs(float(f["x"]) - 150) <= 0.3 and abs(float(f["y"]) - 20) <= 0.3 and abs(float(f["z"]) + 90) <= 0.3
    assert float(q["t3"]) > 0  # knee-up branch
    assert not [p for p in buslog.read(tmp_path / "bus.log") if p.is_sync_write]


def test_ik_matches_the_paper_at_the_stretched_leg(link):
    c, fe, ti = robot.load().link_lengths_mm
    kv = link.cmd(f"fk 0 0 0").kv()
    assert float(kv["x"]) == pytest.approx(c + fe + ti, abs=0.2)
    assert float(kv["z"]) == pytest.approx(0, abs=0.2)


def test_ik_unreachable(link):
    r = link.cmd("ik 400 0 0")
    assert r.code == 5


def test_ik_outside_joint_limits(link):
    # Reachable, but the coxa would have to turn 90 degrees (limit 75).
    r = link.cmd("ik 0 150 -60")
    assert r.code == 6


def test_ping_scan_and_servo_read(link):
    ids = buslog.robot_ids()
    assert link.cmd(f"ping {ids[0]}").kv()["id"] == str(ids[0])
    r = link.cmd("ping 200")
    assert r.code == 9 and "200" in r.final
    scan = link.cmd("scan", timeout_s=20)
    assert scan.kv()["found"] == str(len(ids))
    assert sorted(int(l.split("=")[1]) for l in scan.info) == sorted(ids)
    kv = link.cmd(f"servo {ids[1]}").kv()
    assert kv["id"] == str(ids[1]) and 0 <= int(kv["pos"]) <= 1023
    assert float(kv["volt"]) > 5 and int(kv["temp"]) > 0
    assert link.cmd("servo 200").code == 9


def test_servo_write_inside_and_outside_limits(link, tmp_path):
    ids = buslog.robot_ids()
    lo, hi = buslog.tick_windows()
    i = 2  # a tibia: its window does not cover the whole 0..1023
    assert lo[i] > 0 or hi[i] < 1023
    r = link.cmd(f"servo {ids[i]} {(lo[i] + hi[i]) // 2}")
    assert r.kv() == {"id": str(ids[i]), "goal": str((lo[i] + hi[i]) // 2)}
    outside = lo[i] - 1 if lo[i] > 0 else hi[i] + 1
    assert link.cmd(f"servo {ids[i]} {outside}").code == 6
    packets = buslog.read(tmp_path / "bus.log")
    assert all(len(p.data) >= 6 for p in packets if p.direction == "tx"), "only whole packets on the bus"
    writes = [p for p in packets
              if p.direction == "tx" and p.data[2] == ids[i] and p.data[4] == 0x03 and p.data[5] == 30]
    assert len(writes) == 1  # the refused one never reached the bus


def test_settings_get_set_save_load_defaults(link):
    r = link.cmd("get")
    names = dict(l.strip().split("=") for l in r.info)
    assert set(names) == {"frame_hz", "vbat_min_dv", "link_timeout_ms", "events"}
    # The emulated EEPROM starts erased: no valid image yet.
    assert link.cmd("load").code == 14
    assert link.cmd("set vbat_min_dv 101").final == "ok vbat_min_dv=101"
    assert link.cmd("save").ok
    assert link.cmd("defaults").ok
    assert link.cmd("get vbat_min_dv").info == ["  vbat_min_dv=95"]
    assert link.cmd("load").ok
    assert link.cmd("get vbat_min_dv").info == ["  vbat_min_dv=101"]


def test_frame_rate_setting_changes_the_sync_write_period(link, tmp_path):
    assert link.cmd("stand").ok
    link.cmd("set frame_hz 100")
    t0 = int(link.cmd("status").kv()["t_ms"])
    while int(link.cmd("status").kv()["t_ms"]) < t0 + 500:
        pass
    times, _ = buslog.sync_goals(buslog.read(tmp_path / "bus.log"), buslog.robot_ids())
    late = times[times > (t0 + 100) * 1000]
    assert len(late) > 20
    assert abs(float(np.median(np.diff(late))) - 10000) <= 20



def test_ik_and_fk_agree_with_the_host_reference(link):
    from hexapod import kinematics

    kin = kinematics.Kinematics()
    rng = np.random.default_rng(7)
    # Foot targets around the stance, each typed with 1 decimal as a user would.
    pts = np.round(np.column_stack([rng.uniform(90, 200, 12), rng.uniform(-60, 60, 12),
                                    rng.uniform(-120, -20, 12)]), 1)
    ref = kin.ik(pts)
    assert ref.ok.sum() >= 8
    for p, q, ok in zip(pts, ref.angles_deg, ref.ok):
        r = link.cmd(f"ik {p[0]:.1f} {p[1]:.1f} {p[2]:.1f}")
        if not ok:
            assert r.code in (5, 6), (p, r.final)
            continue
        fw = np.array([float(r.kv()[k]) for k in ("t1", "t2", "t3")])
        assert np.abs(fw - q).max() <= 0.06, (p, fw, q)  # 2-decimal print + firmware accuracy
        x = link.cmd(f"fk {fw[0]:.2f} {fw[1]:.2f} {fw[2]:.2f}").kv()
        back = np.array([float(x[k]) for k in ("x", "y", "z")])
        assert np.abs(back - kin.fk(fw)).max() <= 0.15
