"""`hexapod demo` (what `make demo` runs) end to end on the emulated robot."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hexapod import paths
from hexapod import robot as robot_mod

CYCLES = 2
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _demo(*args, timeout_s=110.0, build=None):
    env = dict(os.environ, HEXAPOD_BUILD=str(build or paths.build_dir()))
    return subprocess.run([sys.executable, "-m", "hexapod.cli", "demo", *args], env=env,
                          capture_output=True, text=True, timeout=timeout_s)


def _processes_mentioning(text: str) -> list[int]:
    found = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) == os.getpid():
            continue
        try:
            cmdline = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if text in cmdline and "pytest" not in cmdline:
            found.append(int(d.name))
    return found


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    for p, hint in ((paths.firmware_elf(), "make firmware"),
                    (paths.native_dir() / "emulator" / "hexapod_emu", "make native")):
        if not p.is_file():
            pytest.fail(f"{p} missing: run `{hint}`")
    out = tmp_path_factory.mktemp("demo") / "out"
    r = _demo("--out", str(out), "--cycles", str(CYCLES))
    return out, r


@pytest.mark.slow
def test_demo_succeeds_and_prints_the_summary(demo_run):
    out, r = demo_run
    assert r.returncode == 0, r.stdout + r.stderr
    assert "errors 0" in r.stdout
    assert "control frames" in r.stdout
    for leg in robot_mod.load().legs:
        assert f"{leg.name} " in r.stdout.split("peak foot force")[1]
    assert str(out) in r.stdout


@pytest.mark.slow
def test_demo_leaves_nothing_running(demo_run):
    out, _ = demo_run
    # The emulator's command line names the bus log in the output folder.
    assert _processes_mentioning(str(out)) == []


@pytest.mark.slow
def test_demo_files(demo_run):
    out, r = demo_run
    s = json.loads((out / "summary.json").read_text())
    for name in s["files"]:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    pngs = [n for n in s["files"] if n.endswith(".png")]
    assert len(pngs) >= 3
    for n in pngs:
        assert (out / n).read_bytes()[:8] == PNG_MAGIC
    with open(out / "simulation.csv") as f:
        rows = list(csv.reader(row for row in f if not row.startswith("#")))
    assert len(rows) > 100 and len(rows[0]) == len(rows[1])
    assert "walk" in (out / "script.txt").read_text()


@pytest.mark.slow
def test_demo_streams_the_walk_and_records_its_phases(demo_run):
    out, _ = demo_run
    s = json.loads((out / "summary.json").read_text())
    assert s["errors"] == []
    assert s["commands_sent"] == s["commands_ok"] >= 4
    with open(out / "phases.csv") as f:
        phases = list(csv.DictReader(f))
    assert len(phases) == s["phase_events"] >= 2 * CYCLES
    supports = [p["support"] for p in phases]
    # Tripod: the supporting set alternates between legs 1-3-5 and 2-4-6 while walking.
    walking = [x for x in supports if x in ("135", "246")]
    assert len(walking) >= 2 * CYCLES - 1
    assert all(a != b for a, b in zip(walking, walking[1:]))
    fw_t = [int(p["fw_t_ms"]) for p in phases]
    assert fw_t == sorted(fw_t)
    # Firmware time between phase changes matches the gait model within 5 %.
    assert s["phase_period_s"] == pytest.approx(s["model_phase_period_s"], rel=0.05)
    # One SYNC_WRITE per control frame at frame_rate_hz, the whole time the firmware ran.
    rb = robot_mod.load()
    assert s["emulated_s"] > CYCLES * s["walk"]["period_s"]
    assert s["control_frames"] == pytest.approx(s["emulated_s"] * rb.raw["gait"]["frame_rate_hz"], rel=0.05)


@pytest.mark.slow
def test_demo_foot_forces_carry_the_robot(demo_run):
    out, _ = demo_run
    s = json.loads((out / "summary.json").read_text())
    rb = robot_mod.load()
    weight_N = rb.total_mass_kg * rb.raw["robot"]["gravity_mps2"]
    peaks = s["peak_force_N"]
    assert list(peaks) == [leg.name for leg in rb.legs]
    # Three legs carry the weight in a tripod, so every foot bears at least a
    # sixth of it at its peak, none more than all of it, and the peaks add up to more.
    assert all(weight_N / 6 <= v <= weight_N * 1.05 for v in peaks.values()), peaks
    assert sum(peaks.values()) >= weight_N
    assert s["min_margin_mm"] > 0


@pytest.mark.parametrize("args, message", [
    (["--cycles", "0"], "cycles must be 1..20"),
    (["--period", "-2"], "period"),
    (["--port", "/dev/does-not-exist"], "/dev/does-not-exist"),
])
def test_demo_refuses_bad_input_and_writes_nothing(tmp_path, args, message):
    out = tmp_path / "out"
    r = _demo("--out", str(out), *args, timeout_s=60)
    assert r.returncode == 1
    assert message in r.stderr
    assert not out.exists()


@pytest.mark.slow
def test_demo_runs_the_same_flow_on_a_named_port(tmp_path, emulator):
    """--port: what a real board gets (the test's emulator stands in for it)."""
    out = tmp_path / "real"
    r = _demo("--port", emulator.port, "--out", str(out), "--cycles", "1")
    assert r.returncode == 0, r.stdout + r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["target"] == emulator.port
    assert s["errors"] == [] and s["phase_events"] >= 2
    assert s["control_frames"] is None and "bus.log" not in s["files"]
    assert "not measured on a real board" in r.stdout
    assert emulator.running          # the demo leaves a robot it did not start alone


def test_demo_without_a_build_says_what_to_build(tmp_path):
    out = tmp_path / "out"
    r = _demo("--out", str(out), build=tmp_path / "no-build", timeout_s=60)
    assert r.returncode == 1
    assert "make firmware" in r.stderr
    assert not out.exists()
