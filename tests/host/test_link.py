"""The robot link against a scripted firmware stand-in on a pseudo-terminal."""

import errno
import os

import pytest
import serial

from fakebot import FakeRobot
from hexapod import link as L


@pytest.fixture
def bot():
    b = FakeRobot()
    yield b
    b.close()


@pytest.fixture
def lk(bot):
    with L.Link.open(bot.path, connect_timeout_s=2.0) as link:
        yield link


def test_open_checks_version_and_records_identity(lk, bot):
    assert lk.identity == L.Identity("hexapod-fw", "0.1.0", 1, "00000000")
    assert bot.received[0] == "version"


def test_reply_fields_and_info_lines_with_an_event_in_between(lk):
    r = lk.command("help")
    assert r.ok and r.info == ("help  lists commands", "walk <length_mm> <height_mm> <period_s> [cycles]")
    ev = lk.wait_event("phase", 1.0, since_t_s=0.0)
    assert ev is not None and ev.fields == {"step": "0", "support": "135", "t_ms": "0"}
    st = lk.command("status")
    assert st.fields["state"] == "relaxed" and st.fields["vbat"] == "11.8"


def test_error_reply_parsed_and_check_raises(lk):
    r = lk.command("dance")
    assert not r.ok and r.code == 1 and r.message == "unknown command"
    with pytest.raises(L.CommandError, match="error 1"):
        lk.command("dance", check=True)


@pytest.mark.parametrize("bad, why", [
    ("", "empty"), ("x" * 64, "at most 63"), ("walk 50 ! 2", "realtime"),
    ("status?", "realtime"), ("st\x01atus", "non-printable"),
])
def test_bad_command_refused_before_sending(lk, bot, bad, why):
    before = list(bot.received)
    with pytest.raises(ValueError, match=why):
        lk.command(bad)
    assert lk.command("status").ok
    assert bot.received == before + ["status"]


def test_halt_sends_bang_and_sees_the_event(lk, bot):
    assert lk.command("stand").ok
    ev = lk.halt()
    assert ev is not None and ev.kind == "halt" and bot.halts == 1
    assert lk.command("walk 50 30 2 1").code == 12


def test_status_heartbeat_event(lk):
    t0 = L.clock()  # before the request: the answer can beat wait_event
    lk.request_status()
    ev = lk.wait_event("status", 1.0, since_t_s=t0)
    assert ev is not None and "state" in ev.fields


def test_subscriber_gets_events_on_host_clock(lk):
    got = []
    unsub = lk.subscribe(got.append)
    t0 = L.clock()
    lk.command("help")
    lk.wait_event("phase", 1.0, since_t_s=t0)
    unsub()
    assert got and all(t0 <= e.host_t_s <= L.clock() for e in got)


def test_late_reply_is_not_taken_for_the_next_command(lk):
    with pytest.raises(L.NoAnswer, match="sleepy"):
        lk.command("sleepy", timeout_s=0.1)
    import time
    time.sleep(0.6)                        # "ok late" arrives now and is discarded
    r = lk.command("gait wave")
    assert r.fields == {"gait": "wave"}


def test_foreign_firmware_refused():
    b = FakeRobot(version_line="ok fw=marlin version=2.1 protocol=1 robot=x")
    try:
        with pytest.raises(L.FirmwareMismatch, match="marlin"):
            L.Link.open(b.path, connect_timeout_s=1.0)
    finally:
        b.close()


def test_other_protocol_version_refused():
    b = FakeRobot(version_line="ok fw=hexapod-fw version=0.9.0 protocol=2 robot=x")
    try:
        with pytest.raises(L.ProtocolMismatch, match="protocol 2"):
            L.Link.open(b.path, connect_timeout_s=1.0)
    finally:
        b.close()


def test_silent_robot_is_reported():
    b = FakeRobot(silent=True)
    try:
        with pytest.raises(L.NoAnswer, match="no answer"):
            L.Link.open(b.path, connect_timeout_s=0.5)
        assert b.received and set(b.received) == {"version"}
    finally:
        b.close()


def test_text_that_is_not_a_reply_is_a_foreign_device():
    b = FakeRobot(silent=True)
    try:
        link = L.Link(L.open_serial(b.path, 115200), port=b.path)
        b.send("Welcome to Commander v1.2")
        with pytest.raises(L.FirmwareMismatch, match="Commander"):
            link.identify(0.6)
        link.close()
    finally:
        b.close()


def test_missing_port():
    with pytest.raises(L.PortNotFound, match="does not exist"):
        L.Link.open("/dev/does-not-exist-hexapod")


def test_busy_port(bot, lk):
    with pytest.raises(L.PortBusy, match="busy"):
        L.Link.open(bot.path)


@pytest.mark.parametrize("code, cls", [(errno.EACCES, L.PortPermission), (errno.EBUSY, L.PortBusy),
                                       (errno.ENOENT, L.PortNotFound)])
def test_open_errors_are_mapped(code, cls):
    err = L.map_open_error("/dev/ttyUSB9", serial.SerialException(code, os.strerror(code)))
    assert isinstance(err, cls) and "/dev/ttyUSB9" in str(err)


def test_unplugged_robot_gives_link_closed(bot, lk):
    bot.close()
    with pytest.raises(L.LinkError):
        for _ in range(50):
            lk.command("status", timeout_s=0.2)


def test_format_number_has_no_exponent():
    assert L.format_number(1e-7) == "0"
    assert L.format_number(-12.5) == "-12.5"
    assert L.format_number(123456789.0) == "123456789"


def _port(dev, vid=None, desc="n/a"):
    from hexapod.ports import PortInfo
    return PortInfo(dev, desc, "", vid, 0x6001 if vid else None, None)


def test_auto_detection_picks_the_single_ftdi_port(monkeypatch):
    from hexapod import ports
    found = [_port("/dev/ttyS0"), _port("/dev/ttyACM0", 0x2341, "Arduino"), _port("/dev/ttyUSB0", 0x0403, "FT232R")]
    assert ports.choose_port(found) == "/dev/ttyUSB0"
    assert ports.choose_port(found[:2], role="DAQ") == "/dev/ttyACM0"
    with pytest.raises(L.PortNotFound, match="several"):
        ports.choose_port(found + [_port("/dev/ttyUSB1", 0x0403)])
    with pytest.raises(L.PortNotFound, match="no USB serial port"):
        ports.choose_port([_port("/dev/ttyS0")])
    monkeypatch.setenv("HEXAPOD_PORT", "/dev/ttyUSB7")
    assert ports.resolve_port(None) == "/dev/ttyUSB7" and ports.resolve_port("/dev/x") == "/dev/x"


def test_firmware_that_refuses_version_is_not_ours():
    b = FakeRobot(version_line="error 1: unknown command")
    try:
        t0 = L.clock()
        with pytest.raises(L.FirmwareMismatch, match="answered 'version'"):
            L.Link.open(b.path, connect_timeout_s=5.0)
        assert L.clock() - t0 < 2.0 and b.received == ["version", "version"]
    finally:
        b.close()


def test_host_protocol_constants_agree_with_the_spec_and_the_firmware():
    """The host checks the firmware against these, so both sides must say the same."""
    import re
    from hexapod.paths import repo_root
    root = repo_root()
    spec = (root / "shared" / "protocol.md").read_text()
    version_h = (root / "firmware" / "core" / "version.h").read_text()
    cmd_h = (root / "firmware" / "core" / "cmd.h").read_text()
    assert re.search(r"\(protocol (\d+)\)", spec).group(1) == str(L.PROTOCOL_VERSION)
    assert re.search(r"FW_PROTOCOL_VERSION (\d+)", version_h).group(1) == str(L.PROTOCOL_VERSION)
    assert re.search(r'FW_NAME "([^"]+)"', version_h).group(1) == L.FIRMWARE_NAME
    assert f"fw={L.FIRMWARE_NAME}" in spec
    assert re.search(r"at most (\d+) characters", spec).group(1) == str(L.MAX_LINE_CHARS)
    assert int(re.search(r"CMD_LINE_MAX (\d+)u?", cmd_h).group(1)) == L.MAX_LINE_CHARS
