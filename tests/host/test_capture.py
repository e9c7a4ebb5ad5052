"""The capture loop against the pseudo-terminal DAQ simulator (and the fake robot)."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from fakebot import FakeRobot
from hexapod import capture, daq, daqsim
from hexapod.link import Link
from hexapod.stream import parse_script

CAL = {f"ch{i + 1}": {"gain": daqsim.GAIN_N_PER_COUNT, "offset": -daqsim.ZERO_COUNTS * daqsim.GAIN_N_PER_COUNT}
       for i in range(6)}


def const_force(value_N):
    return lambda t: np.full((len(t), 6), value_N) + np.arange(6)


def check_whole_rows(path, n_cols):
    text = open(path).read()
    assert text.endswith("\n")
    lines = text.splitlines()
    assert all(len(l.split(",")) == n_cols for l in lines)
    return lines


def run(sim, out, **kw):
    path = sim.start()
    try:
        return capture.run_capture(path, out, channels=daq.make_channels(6, CAL), fmt=daq.LineFormat(6),
                                   baud=1_000_000, **kw)[0]
    finally:
        sim.stop()


def test_gaps_and_garbage_counted_and_never_written(tmp_path):
    sim = daqsim.DaqSim(1000, count=2500, gap_every=1000, gap_len=4, garbage_every=250, signal=const_force(5.0))
    out = tmp_path / "run.csv"
    st = run(sim, out, duration_s=3.0)
    assert st.rows == sim.stats.sent == 2500 - 12
    assert (st.gaps, st.lost) == (2, 8)                 # the gap at sample 0 is before the first row
    assert st.malformed == sim.stats.garbage == 10
    lines = check_whole_rows(out, 9)
    cols, meta = daq.read_capture(out)
    assert np.all(np.diff(cols["sample"]) >= 1) and np.all(np.diff(cols["host_t_s"]) >= 0)
    np.testing.assert_allclose(cols["ch1_N"].mean(), 5.0, atol=0.05)
    np.testing.assert_allclose(cols["ch6_N"].mean(), 10.0, atol=0.05)
    assert meta["complete"] and meta["stats"]["gaps"] == 2 and meta["stats"]["malformed"] == 10
    assert meta["channels"][0]["gain_N_per_unit"] == daqsim.GAIN_N_PER_COUNT
    assert len(meta["robot_description"]["sha256"]) == 64 and len(lines) == st.rows + 1


def test_unplugged_daq_leaves_a_valid_file(tmp_path):
    sim = daqsim.DaqSim(1000, disconnect_after_s=0.6, signal=const_force(1.0))
    out = tmp_path / "run.csv"
    st = run(sim, out, duration_s=5.0)
    assert st.ended_by == "disconnected" and st.elapsed_s < 3.0
    assert 0 < st.rows <= sim.stats.sent and st.gaps == 0
    check_whole_rows(out, 9)
    meta = json.loads(daq.sidecar_paths(out)[0].read_text())
    assert meta["complete"] and "disconnect" in meta


def test_tare_zeroes_the_first_second(tmp_path):
    sim = daqsim.DaqSim(500, count=1000, signal=const_force(7.0))
    out = tmp_path / "run.csv"
    st = run(sim, out, duration_s=2.5, tare_s=1.0)
    cols, meta = daq.read_capture(out)
    assert st.rows == 1000
    for i in range(6):
        np.testing.assert_allclose(cols[f"ch{i + 1}_N"].mean(), 0.0, atol=0.01)
        assert meta["channels"][i]["tare_N"] == pytest.approx(-(7.0 + i), abs=0.02)
    assert 400 <= meta["tare_samples"] <= 600


def test_robot_events_on_the_same_clock_and_gait_in_metadata(tmp_path):
    bot = FakeRobot(time_scale=0.1)
    sim = daqsim.DaqSim(500, signal=const_force(2.0))
    out = tmp_path / "run.csv"
    # 2 cycles: 2 x 2 + 3 steps of 0.1 s (a 2 s period at time_scale 0.1), then margin
    steps = parse_script("stand\nwait 0.2\ngait tripod\nwalk 40 25 2 2\nwait 1.2\n")
    try:
        with Link.open(bot.path, connect_timeout_s=2.0) as lk:
            st = run(sim, out, link=lk, steps=steps, tail_s=0.3)
    finally:
        bot.close()
    assert st.ended_by == "script done"
    ev = np.genfromtxt(daq.sidecar_paths(out)[1], delimiter=",", names=True, dtype=None, encoding="utf-8")
    phases = ev[ev["event"] == "phase"]
    assert len(phases) == 7 and set(phases["support"]) == {135, 246}
    cols, meta = daq.read_capture(out)
    assert cols["host_t_s"][0] <= phases["host_t_s"][0] and phases["host_t_s"][-1] <= cols["host_t_s"][-1]
    assert meta["firmware"]["firmware"] == "hexapod-fw"
    assert meta["gait"] == {"gait": "tripod", "walks": [{"length_mm": 40.0, "height_mm": 25.0,
                                                          "period_s": 2.0, "cycles": 2.0}]}
    assert meta["robot_state"]["status"]["state"] == "relaxed"


def test_capture_refuses_bad_input_and_writes_nothing(tmp_path):
    out = tmp_path / "x.csv"
    with pytest.raises(ValueError, match="duration"):
        capture.run_capture("/dev/null", out, channels=daq.make_channels(6), fmt=daq.LineFormat(6),
                            duration_s=-1)
    with pytest.raises(ValueError, match="3 channels"):
        capture.Capture(out, daq.make_channels(3), daq.LineFormat(6))
    assert not out.exists()


def _cli_capture(tmp_path, sim_path, *extra):
    out = tmp_path / "run.csv"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.Popen([sys.executable, "-m", "hexapod.cli", "capture", "--daq", sim_path, "--daq-baud",
                          "1000000", "--out", str(out), *extra], stderr=subprocess.PIPE, text=True, env=env)
    return p, out


def _wait_rows(out, n, timeout_s=10.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if out.exists() and out.read_text().count("\n") > n:
            return
        time.sleep(0.05)
    raise AssertionError(f"{out} never got {n} rows")


@pytest.mark.slow
def test_killed_capture_file_ends_at_a_whole_row(tmp_path):
    with daqsim.DaqSim(2000, signal=const_force(3.0)) as sim:
        p, out = _cli_capture(tmp_path, sim.path, "--quiet")
        _wait_rows(out, 500)
        p.kill()
        p.wait()
    lines = check_whole_rows(out, 9)
    cols, meta = daq.read_capture(out)
    assert len(cols["sample"]) == len(lines) - 1 >= 500
    assert np.all(np.diff(cols["sample"]) == 1)
    assert meta["complete"] is False                   # the sidecar says the run did not end cleanly


@pytest.mark.slow
def test_ctrl_c_closes_the_run(tmp_path):
    with daqsim.DaqSim(1000, signal=const_force(3.0)) as sim:
        p, out = _cli_capture(tmp_path, sim.path)
        _wait_rows(out, 200)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=10)
    assert p.returncode == 130 and "last whole row" in err
    meta = json.loads(daq.sidecar_paths(out)[0].read_text())
    assert meta["complete"] and meta["stats"]["ended_by"] == "interrupted"
    assert meta["stats"]["rows"] == len(check_whole_rows(out, 9)) - 1


@pytest.mark.slow
def test_cli_reports_gaps_malformed_and_disconnect(tmp_path):
    with daqsim.DaqSim(1000, gap_every=300, garbage_every=200, disconnect_after_s=1.0) as sim:
        p, out = _cli_capture(tmp_path, sim.path, "--duration", "5")
        _, err = p.communicate(timeout=15)
    assert p.returncode == 3
    assert "disconnected" in err and "malformed" in err and "gap(s)" in err and "elapsed" in err
    check_whole_rows(out, 9)


def test_busy_daq_port_is_reported(tmp_path):
    from hexapod.link import PortBusy, open_serial
    with daqsim.DaqSim(100) as sim:
        holder = open_serial(sim.path, 115200)
        try:
            with pytest.raises(PortBusy, match="busy"):
                capture.run_capture(sim.path, tmp_path / "x.csv", channels=daq.make_channels(6),
                                    fmt=daq.LineFormat(6), duration_s=1)
        finally:
            holder.close()
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.slow
def test_daqsim_cli_and_its_calibration_give_the_robot_weight(tmp_path):
    from hexapod import robot
    cal = tmp_path / "cal.toml"
    sim = subprocess.Popen([sys.executable, "-m", "hexapod.cli", "daqsim", "--rate", "500", "--count", "1000",
                            "--duration", "20", "--write-cal", str(cal)], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
    try:
        path = sim.stdout.readline().split()[1]
        out = tmp_path / "run.csv"
        r = subprocess.run([sys.executable, "-m", "hexapod.cli", "capture", "--daq", path, "--daq-baud", "1000000",
                            "--out", str(out), "--duration", "3", "--cal", str(cal), "--quiet"],
                           capture_output=True, text=True, timeout=30)
    finally:
        sim.terminate()
        sim.wait(timeout=10)
    assert r.returncode == 0, r.stderr
    cols, meta = daq.read_capture(out)
    assert len(cols["sample"]) == 1000
    total = sum(cols[f"ch{i + 1}_N"] for i in range(6))
    rb = robot.load()
    np.testing.assert_allclose(total.mean(), rb.total_mass_kg * rb.raw["robot"]["gravity_mps2"], rtol=0.01)
    assert meta["channels"][0]["gain_N_per_unit"] == daqsim.GAIN_N_PER_COUNT


@pytest.mark.slow
def test_ctrl_c_of_a_capture_that_drives_the_robot_halts_it(tmp_path):
    bot = FakeRobot(time_scale=0.1)
    script = tmp_path / "s.txt"
    script.write_text("stand\nwait 0.2\nwalk 50 30 2 0\nwait 30\nstop\n")
    try:
        with daqsim.DaqSim(500, signal=const_force(1.0)) as sim:
            p, out = _cli_capture(tmp_path, sim.path, "--robot", bot.path, "--script", str(script), "--quiet")
            end = time.monotonic() + 15
            while "walk 50 30 2 0" not in bot.received and time.monotonic() < end:
                time.sleep(0.05)
            _wait_rows(out, 100)
            p.send_signal(signal.SIGINT)
            _, err = p.communicate(timeout=15)
    finally:
        bot.close()
    assert p.returncode == 130 and bot.halts == 1 and "stop" not in bot.received
    ev = open(daq.sidecar_paths(out)[1]).read()
    assert ",phase," in ev and ",halt," in ev
