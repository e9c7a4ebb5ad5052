#!/usr/bin/env bash
# Highest sample rate `hexapod capture` records with zero loss from a
# pseudo-terminal DAQ paced to 1,000,000 baud (10 bits a byte), six channels,
# and the capture's CPU (its own process time / wall time, one core = 100%).
# A second line shows the capture's own ceiling with the pacing removed.
#   bench capture_6ch rate_hz=N cpu_pct=N link_max_hz=N host_t_p99_ms=N
#   bench capture_6ch_unpaced rate_hz=N cpu_pct=N
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
exec "$PY" - <<'PYEOF'
import json, subprocess, sys, tempfile, time
import numpy as np
from pathlib import Path
from hexapod import daq, daqsim

SECONDS_PER_TRIAL = 2.0
CHANNELS = 6

def trial(rate_hz, baud, tmp):
    n = int(rate_hz * SECONDS_PER_TRIAL)
    sim = daqsim.DaqSim(rate_hz, CHANNELS, baud=baud, count=n)
    path = sim.start()
    out = Path(tmp) / f"cap_{int(rate_hz)}_{baud or 0}.csv"
    cmd = [sys.executable, "-m", "hexapod.cli", "capture", "--daq", path, "--daq-baud", str(baud or 1_000_000),
           "--out", str(out), "--duration", str(SECONDS_PER_TRIAL + 1.0), "--quiet"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    sim.stop()
    if not daq.sidecar_paths(out)[0].exists():
        sys.exit(f"capture did not run: {proc.stderr.strip()[-400:]}")
    meta = json.loads(daq.sidecar_paths(out)[0].read_text())
    st = meta["stats"]
    lossless = (proc.returncode == 0 and st["rows"] == n and st["gaps"] == 0 and st["malformed"] == 0
                and sim.stats.dropped == 0)
    # All of the run's CPU charged to the seconds the samples were streaming.
    cpu_pct = 100.0 * st["cpu_s"] / SECONDS_PER_TRIAL
    cols, _ = daq.read_capture(out)
    st["host_t_p99_ms"] = host_time_error_ms(cols)
    return lossless, cpu_pct, st, sim.stats

def host_time_error_ms(cols):
    """99th percentile of |host time - straight-line fit on device time|: how well rows
    can be lined up with robot events stamped on the host clock."""
    t, d = cols["host_t_s"], cols["device_t_s"]
    if len(t) < 10:
        return float("nan")
    resid = t - np.polyval(np.polyfit(d, t, 1), d)
    return 1e3 * float(np.percentile(np.abs(resid), 99))

def line_bytes(rate_hz):
    """Mean line length of a trial at ``rate_hz`` (counter and time widths grow with it)."""
    sim = daqsim.DaqSim(rate_hz, CHANNELS)
    n = int(rate_hz * SECONDS_PER_TRIAL)
    text, k = sim._lines(0, n)
    return len(text) / k

with tempfile.TemporaryDirectory() as tmp:
    link_max = 2000.0
    for _ in range(3):
        link_max = 100_000 / line_bytes(link_max)
    best = None
    for frac in (0.25, 0.5, 0.75, 0.9, 0.95, 0.99):
        rate = round(link_max * frac)
        ok, cpu, st, ss = trial(rate, 1_000_000, tmp)
        print(f"  paced {rate} Hz: rows {st['rows']} gaps {st['gaps']} dropped {ss.dropped} (pty full {ss.pty_full}) cpu {cpu:.1f}% host-time p99 {st['host_t_p99_ms']:.2f} ms",
              file=sys.stderr, flush=True)
        if not ok:
            break
        best = (rate, cpu, st["host_t_p99_ms"])
    if best is None:
        sys.exit("capture lost samples even at a quarter of the link rate")
    print(f"bench capture_6ch rate_hz={best[0]} cpu_pct={best[1]:.1f} link_max_hz={link_max:.0f} "
          f"host_t_p99_ms={best[2]:.2f}", flush=True)
    top = None
    for rate in (5000, 10000, 15000, 20000):
        ok, cpu, st, ss = trial(rate, None, tmp)
        print(f"  unpaced {rate} Hz: rows {st['rows']} gaps {st['gaps']} dropped {ss.dropped} (pty full {ss.pty_full}) cpu {cpu:.1f}%",
              file=sys.stderr, flush=True)
        if not ok:
            break
        top = (rate, cpu)
    if top:
        print(f"bench capture_6ch_unpaced rate_hz={top[0]} cpu_pct={top[1]:.1f}")
PYEOF
