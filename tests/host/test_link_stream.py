"""Scripts, the walk helper and the link CLI commands against the fake robot."""

import os
import signal
import subprocess
import sys
import time

import pytest

from fakebot import FakeRobot
from hexapod import cli, robot
from hexapod.link import Link, LinkError
from hexapod.stream import ScriptError, WalkParams, parse_script, stream_script, walk


@pytest.fixture
def bot():
    b = FakeRobot()
    yield b
    b.close()


@pytest.fixture
def lk(bot):
    with Link.open(bot.path, connect_timeout_s=2.0) as link:
        yield link


def test_parse_script_comments_blanks_waits():
    steps = parse_script("# warm up\n\nstand   # body up\nwait 1.5\n  walk 50 30 2 3\n")
    assert [(s.lineno, s.command, s.wait_s) for s in steps] == [
        (3, "stand", 0.0), (4, None, 1.5), (5, "walk 50 30 2 3", 0.0)]


@pytest.mark.parametrize("text, lineno, msg", [
    ("stand\nwait\n", 2, "one number"), ("stand\nwait soon\n", 2, "not a number"),
    ("wait -1\n", 1, "0..3600"), ("stand\n\nwalk 1 2 3 !\n", 3, "realtime"), ("x" * 70, 1, "at most 63"),
    ("wait nan\n", 1, "0..3600"),
])
def test_bad_script_line_refused_with_its_number(text, lineno, msg):
    with pytest.raises(ScriptError, match=msg) as e:
        parse_script(text)
    assert e.value.lineno == lineno


def test_stream_acks_each_line_and_stops_at_the_first_error(lk, bot):
    steps = parse_script("stand\ngait wave\n\nfly away\nstand\n")
    seen = []
    res = stream_script(lk, steps, on_progress=lambda d, t, s, r: seen.append((d, t, s.lineno, r.ok)))
    assert not res.ok and res.error_lineno == 4 and res.error.code == 1
    assert bot.received[-3:] == ["stand", "gait wave", "fly away"]
    assert seen == [(1, 4, 1, True), (2, 4, 2, True), (3, 4, 4, False)]


def test_wait_sends_the_heartbeat(lk):
    events = []
    t0 = time.monotonic()
    res = stream_script(lk, parse_script("wait 0.35\nstatus\n"), heartbeat_s=0.1, on_event=events.append)
    assert res.ok and res.acked == 1 and time.monotonic() - t0 >= 0.35
    assert sum(e.kind == "status" for e in events) >= 3


def test_window_keeps_order_and_bound(lk, bot):
    lines = [f"gait {g}" for g in ("tripod", "ripple", "wave")] * 4
    peak = []
    orig = lk.submit

    def submit(line):
        peak.append(lk.in_flight() + 1)
        return orig(line)
    lk.submit = submit
    res = stream_script(lk, parse_script("\n".join(lines)), window=3)
    assert res.ok and res.acked == 12 and max(peak) <= 3
    assert [r.fields["gait"] for _, r in res.replies] == [l.split()[1] for l in lines]
    with pytest.raises(ValueError, match="window"):
        stream_script(lk, [], window=0)


def test_walk_waits_for_stopped_and_reports_phases(lk):
    phases = []
    p = WalkParams.from_robot(robot.load(), cycles=2)
    assert p.command() == "walk 50 30 2 2"
    ev = walk(lk, p, on_event=lambda e: e.kind == "phase" and phases.append(e))
    assert ev.kind == "stopped" and len(phases) == 2 * 2 + 3


def test_walk_waits_out_the_stop_ramp():
    # Real time: 1 cycle of 0.2 s walks 5 steps of 0.1 s, 0.5 s in all, longer
    # than cycles x period + settle; the budget must allow for the ramp down.
    b = FakeRobot(time_scale=1.0, stand_delay_s=0.0)
    try:
        with Link.open(b.path, connect_timeout_s=2.0) as link:
            ev = walk(link, WalkParams(40, 25, 0.2, 1), settle_s=0.15)
            assert ev.kind == "stopped"
    finally:
        b.close()


def test_walk_refused_is_a_command_error(lk):
    with pytest.raises(LinkError, match="error 5"):
        walk(lk, WalkParams(500, 30, 2, 1))


@pytest.mark.parametrize("kw, msg", [({"cycles": -1}, "cycles"), ({"period_s": 0}, "period"),
                                     ({"gait": "gallop"}, "gait")])
def test_walk_params_checked(kw, msg):
    with pytest.raises(ValueError, match=msg):
        WalkParams.from_robot(robot.load(), **kw).command()


def test_cli_send_exit_status(bot, capsys):
    assert cli.main(["send", "--port", bot.path, "status"]) == 0
    assert "state=relaxed" in capsys.readouterr().out
    assert cli.main(["send", "--port", bot.path, "fly"]) == 1
    assert "error 1: unknown command" in capsys.readouterr().out
    assert cli.main(["send", "--port", "/dev/nope-hexapod", "status"]) == 3
    assert "does not exist" in capsys.readouterr().err


def test_cli_stream_reports_the_error_line(bot, tmp_path, capsys):
    f = tmp_path / "s.txt"
    f.write_text("stand\n# comment\nwalk 500 30 2 1\nsit\n")
    assert cli.main(["stream", "--port", bot.path, str(f)]) == 1
    err = capsys.readouterr().err
    assert "line 3: error 5" in err and "[1/3] line 1: stand -> ok" in err
    assert "sit" not in bot.received
    f.write_text("stand\nwait x\n")
    n = len(bot.received)
    assert cli.main(["stream", "--port", bot.path, str(f)]) == 2
    assert "line 2" in capsys.readouterr().err and len(bot.received) == n


def test_cli_walk(bot, capsys):
    assert cli.main(["walk", "--port", bot.path, "--cycles", "1", "--period-s", "1"]) == 0
    out = capsys.readouterr()
    assert "walk 50 30 1 1" in out.err and out.out.count("# phase") == 2 * 1 + 3 and "# stopped" in out.out


@pytest.mark.slow
def test_ctrl_c_during_stream_sends_halt(bot, tmp_path):
    f = tmp_path / "s.txt"
    f.write_text("stand\nwalk 50 30 2 0\nwait 30\nstop\n")
    p = subprocess.Popen([sys.executable, "-m", "hexapod.cli", "stream", "--port", bot.path, str(f)],
                         stderr=subprocess.PIPE, text=True, env=dict(os.environ, PYTHONUNBUFFERED="1"))
    end = time.monotonic() + 10
    while "walk 50 30 2 0" not in bot.received and time.monotonic() < end:
        time.sleep(0.05)
    time.sleep(0.3)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=10)
    assert p.returncode == 130 and bot.halts == 1 and "robot halted" in err
    assert "stop" not in bot.received


def test_monitor_from_a_pipe(bot):
    p = subprocess.run([sys.executable, "-m", "hexapod.cli", "monitor", "--port", bot.path],
                       input="status\nfly\n!\nwalk 50 30 2 1\n", capture_output=True, text=True, timeout=20)
    assert p.returncode == 0
    out = p.stdout.splitlines()
    assert any(l.startswith("ok state=relaxed") for l in out)
    assert "error 1: unknown command" in out and "# halt" in out
    assert any(l.startswith("error 12") for l in out)


def test_ports_lists_and_explains(capsys):
    assert cli.main(["ports"]) == 0
    assert "robot:" in capsys.readouterr().out


def test_monitor_on_a_terminal_colours_events_apart(bot, tmp_path):
    import pty
    import select
    master, slave = pty.openpty()
    p = subprocess.Popen([sys.executable, "-m", "hexapod.cli", "monitor", "--port", bot.path],
                         stdin=slave, stdout=slave, stderr=slave, env=dict(os.environ, HOME=str(tmp_path)))
    os.close(slave)
    out = b""

    def read_until(token, timeout_s=10.0):
        nonlocal out
        end = time.monotonic() + timeout_s
        while token not in out and time.monotonic() < end:
            if select.select([master], [], [], 0.1)[0]:
                out += os.read(master, 4096)
        return token in out
    try:
        assert read_until(b"> ")
        os.write(master, b"help\r")
        assert read_until(b"\x1b[36m# phase step=0")          # the event, in the event colour
        assert read_until(b"\x1b[32mok\x1b[0m")               # the final line, in the ok colour
        os.write(master, b"exit\r")
        p.wait(timeout=10)
    finally:
        if p.poll() is None:
            p.kill()
        os.close(master)
    assert p.returncode == 0 and (tmp_path / ".hexapod_history").read_text().splitlines()[-2:] == ["help", "exit"]
