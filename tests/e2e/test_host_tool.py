"""The host tool (link, send, stream, walk, Ctrl-C, capture) against the real ELF in the emulator."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from hexapod import capture, daq, daqsim, robot
from hexapod.link import PROTOCOL_VERSION, Link
from hexapod.stream import WalkParams, parse_script, stream_script, walk

ENV = dict(os.environ, PYTHONUNBUFFERED="1")


@pytest.fixture
def lk(emulator):
    with Link.open(emulator.port, connect_timeout_s=10.0, reply_timeout_s=5.0) as link:
        yield link


def hexapod(*args, timeout=60, **kw):
    return subprocess.run([sys.executable, "-m", "hexapod.cli", *args], capture_output=True, text=True,
                          timeout=timeout, env=ENV, **kw)


def test_identity_matches_this_checkout(lk):
    ident = lk.identity
    assert ident.firmware == "hexapod-fw" and ident.protocol == PROTOCOL_VERSION
    assert ident.matches_robot(robot.load().sha256)


def test_send_prints_reply_and_exit_status(emulator):
    ok = hexapod("send", "--port", emulator.port, "ik", "130", "0", "-90")
    assert ok.returncode == 0 and ok.stdout.startswith("ok t1=")
    bad = hexapod("send", "--port", emulator.port, "walk", "9999", "30", "2", "1")
    assert bad.returncode == 1 and bad.stdout.startswith("error ")
    unknown = hexapod("send", "--port", emulator.port, "dance")
    assert unknown.returncode == 1 and unknown.stdout.startswith("error 1:")


def test_stream_with_waits_stops_at_the_error_line(lk):
    steps = parse_script("# demo\nstand\nwait 0.3\ngait tripod\nfk 0 0 90\nbogus 1\nsit\n")
    res = stream_script(lk, steps, heartbeat_s=0.1)
    assert not res.ok and res.error_lineno == 6 and res.error.code == 1
    assert res.acked == 3 and res.sent == 4
    assert lk.command("status").fields["state"] != "sitting"


def test_walk_runs_its_cycles_and_reports_phases(lk):
    phases = []
    p = WalkParams.from_robot(robot.load(), cycles=2, period_s=1.0)
    ev = walk(lk, p, on_event=lambda e: e.kind == "phase" and phases.append(e), settle_s=30.0)
    assert ev.kind == "stopped"
    supports = {e.fields["support"] for e in phases}
    assert supports >= {"135", "246"}
    steps = [int(e.fields["step"]) for e in phases]
    assert steps == sorted(steps)
    t_ms = [int(e.fields["t_ms"]) for e in phases]
    assert t_ms == sorted(t_ms)


def test_cli_walk(emulator):
    r = hexapod("walk", "--port", emulator.port, "--cycles", "1", "--period-s", "1")
    assert r.returncode == 0, r.stderr
    assert "# phase" in r.stdout and "# stopped" in r.stdout


@pytest.mark.slow
def test_ctrl_c_halts_the_walking_robot(emulator, tmp_path):
    script = tmp_path / "s.txt"
    script.write_text("stand\nwait 1\nwalk 40 25 1 0\nwait 60\nstop\n")
    p = subprocess.Popen([sys.executable, "-m", "hexapod.cli", "stream", "--port", emulator.port, str(script)],
                         stderr=subprocess.PIPE, text=True, env=ENV)
    end, seen = time.monotonic() + 30, ""
    while time.monotonic() < end and "walk 40 25 1 0 -> ok" not in seen:
        seen += p.stderr.readline()
    time.sleep(0.5)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=20)
    assert p.returncode == 130 and "robot halted" in err
    with Link.open(emulator.port, connect_timeout_s=10.0) as lk:
        assert lk.command("status").fields["state"] == "halted"
        assert lk.command("walk 40 25 1 1").code == 12


@pytest.mark.slow
def test_capture_records_phase_events_with_the_daq(emulator, tmp_path):
    out = tmp_path / "run.csv"
    steps = parse_script("stand\nwait 1\ngait tripod\nwalk 40 25 1 2\nwait 3\n")
    with daqsim.DaqSim(500) as sim, Link.open(emulator.port, connect_timeout_s=10.0) as lk:
        st, res = capture.run_capture(sim.path, out, channels=daq.make_channels(6), fmt=daq.LineFormat(6),
                                      baud=1_000_000, link=lk, steps=steps, tail_s=0.5)
    # The capture may end inside a line the DAQ is still sending (a short pty
    # write under load); Capture.close counts that one cut-off line. No line is bad.
    cut = "(partial last line)"
    assert res.ok and st.rows > 1000 and st.malformed <= 1
    assert [e for e in st.malformed_examples if e != cut] == []
    assert st.lost <= sim.stats.dropped            # a gap is only ever a sample the DAQ side lost
    ev = np.genfromtxt(daq.sidecar_paths(out)[1], delimiter=",", names=True, dtype=None, encoding="utf-8")
    phases = ev[ev["event"] == "phase"]
    assert len(phases) >= 4 and {135, 246} <= set(phases["support"].tolist())
    cols, meta = daq.read_capture(out)
    assert cols["host_t_s"][0] < phases["host_t_s"][0] < cols["host_t_s"][-1]
    assert meta["firmware"]["protocol"] == PROTOCOL_VERSION
    assert meta["gait"]["walks"][0]["period_s"] == 1.0
    assert meta["robot_description"]["sha256"].startswith(meta["firmware"]["robot_sha8"])


def test_cli_stream_script_with_waits_and_an_error_line(emulator, tmp_path):
    script = tmp_path / "walk.txt"
    script.write_text("# two cycles, then a typo\nstand\nwait 0.5\ngait tripod\nwalk 40 25 1 2\nwait 1\n"
                      "pose 0 0 0 0 0 0 0 0\nsit\n")
    r = hexapod("stream", "--port", emulator.port, str(script))
    assert r.returncode == 1
    assert "line 7: error 2" in r.stderr and "[4/7] line 5: walk 40 25 1 2 -> ok" in r.stderr
    assert "# phase" in r.stderr
