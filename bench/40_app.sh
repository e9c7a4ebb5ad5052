#!/usr/bin/env bash
# The firmware application on the emulated robot (the real ELF in simavr,
# 18 virtual servos), walking a tripod gait at 50, 100 and 200 Hz:
#   bench app_frame_<hz>hz cycles=N max_cycles=N busy_cycles=N idle_pct=N overruns=N
#     cycles/max_cycles: one control frame (gait, body transform, IK, limit
#       check, SYNC_WRITE, one servo's health READ), timed by the firmware
#       with Timer1 (0.5 us = 8 cycles resolution) and reported by `stats`;
#     busy_cycles: all cycles the CPU was awake per frame (frames, host link,
#       interrupts), from simavr's cycle counter minus the cycles it slept;
#     idle_pct: share of the time the CPU slept.
#   bench app_size flash_bytes=N ram_bytes=N flash_budget=32768 ram_budget=2048 flash_ok=0|1 ram_ok=0|1
#   bench app_stack max_bytes=N ram_free_bytes=N   (stack painted by the emulator)
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
exec "$PY" - <<'PYEOF'
import re, subprocess, sys, time
from hexapod import emulator as emu_mod, paths

sys.path.insert(0, "tests/e2e")
from conftest import Link  # the same line-level helper the e2e tests use

F_CPU = 16_000_000
WALK_S = 2.0

def status(link):
    return link.cmd("status").kv()

def wait_state(link, state):
    end = time.monotonic() + 30
    while status(link)["state"] != state:
        if time.monotonic() > end:
            raise SystemExit(f"bench app: never reached {state}")
        time.sleep(0.02)

def emu_time_s(link):
    return int(status(link)["t_ms"]) / 1000

with emu_mod.Emulator(fast=True) as emu:
    link = Link(emu.port)
    link.sync()
    assert link.cmd("stand").ok
    wait_state(link, "standing")
    for hz in (50, 100, 200):
        assert link.cmd(f"set frame_hz {hz}").ok
        r = link.cmd("walk 40 25 1.0")
        assert r.ok, r.final
        t0 = emu_time_s(link)
        while emu_time_s(link) < t0 + 0.3:
            time.sleep(0.02)
        link.cmd("stats")  # opens the measuring window
        s0 = emu.stats()
        while emu_time_s(link) < t0 + 0.3 + WALK_S:
            time.sleep(0.05)
        st = link.cmd("stats").kv()
        s1 = emu.stats()
        frames = int(st["frames"])
        cycles = s1["cycles"] - s0["cycles"]
        sleep = s1["sleep_cycles"] - s0["sleep_cycles"]
        print(f"bench app_frame_{hz}hz cycles={int(st['frame_us']) * 16} max_cycles={int(st['frame_max_us']) * 16} "
              f"busy_cycles={(cycles - sleep) // max(frames, 1)} idle_pct={100 * sleep / cycles:.1f} "
              f"overruns={st['overruns']} frames={frames}", flush=True)
        assert link.cmd("stop").ok
        link.wait_event("# stopped", 30)
        wait_state(link, "standing")
    link.close()
stats = emu.stop() or {}

size = subprocess.run(["avr-size", "-A", str(paths.firmware_elf())], capture_output=True, text=True, check=True).stdout
sec = {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\.\w+)\s+(\d+)", size, re.M)}
flash = sec.get(".text", 0) + sec.get(".data", 0)
ram = sec.get(".data", 0) + sec.get(".bss", 0)
# The issue's budgets (the CMake build fails above them: FLASH_BUDGET_BYTES).
print(f"bench app_size flash_bytes={flash} ram_bytes={ram} flash_budget=32768 ram_budget=2048 "
      f"flash_ok={int(flash <= 32768)} ram_ok={int(ram <= 2048)}")
# Run once more for the stack: the emulator reports the high-water mark at exit.
with emu_mod.Emulator(fast=True) as emu:
    link = Link(emu.port)
    link.sync()
    for line in ("help", "get", "stand"):
        link.cmd(line, timeout_s=20)
    wait_state(link, "standing")
    assert link.cmd("walk 40 25 1.0 1").ok
    link.wait_event("# stopped", 30)
    link.cmd("scan", timeout_s=30)
    link.close()
    st = emu.stats()
print(f"bench app_stack max_bytes={st['stack_max']} ram_free_bytes={4096 - ram - st['stack_max']}")
PYEOF
