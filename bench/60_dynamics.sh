#!/usr/bin/env bash
# Host dynamics throughput: a 10-minute log at 1 kHz (600,000 samples, six
# legs) of the default tripod walk from the gait reference (its 200 Hz frames
# resampled to 1 kHz, one steady cycle repeated), with servo-tick
# noise on the joint angles, through the whole pipeline (feet by FK, body
# wrench, eq 20, the friction-cone QP where eq 20 breaks the limits,
# Newton-Euler torques of all 18 joints, stability margin).
#   bench dynamics_600k samples_per_s=N seconds=N qp_solved=N qp_infeasible=N
#   bench dynamics_torques samples_per_s=N      (Newton-Euler, six legs)
#   bench dynamics_minnorm samples_per_s=N      (eq 20 alone)
#   bench dynamics_qp solves_per_s=N            (Clarabel, one sample each)
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
exec "$PY" - <<'PYEOF'
import time
from dataclasses import replace

import numpy as np

from hexapod import dynamics, forces, robot, simulate

RATE_HZ = 1000.0
N = 600_000

rb = robot.load()
params = replace(simulate.GaitParams.from_robot(rb), rate_hz=RATE_HZ, cycles=3)
g = simulate.gait_samples(rb, params)
T, t0 = params.period_s, g["cycle_start_s"] + params.period_s
one = (g["t_s"] >= t0 - 1e-9) & (g["t_s"] < t0 + T - 1e-9)   # one steady cycle
reps = -(-N // one.sum())
tile = lambda a: np.concatenate([a[one]] * reps)[:N]
t = np.arange(N) / RATE_HZ
rng = np.random.default_rng(0)
tick_rad = np.radians(rb.deg_per_tick)
q = tile(g["q_rad"]) + rng.uniform(-tick_rad / 2, tick_rad / 2, (N, 6, 3))
qd, qdd = tile(g["qd_rad_s"]), tile(g["qdd_rad_s2"])
support = tile(g["support"])

t0 = time.perf_counter()
a = simulate.analyse(rb, t, q, qd, qdd, support, mu=params.mu)
dt = time.perf_counter() - t0
print(f"bench dynamics_600k samples_per_s={N / dt:.0f} seconds={dt:.2f} "
      f"qp_solved={int(a.qp_solved.sum())} qp_infeasible={int((~a.qp_feasible).sum())}")

model = dynamics.leg_model(rb)
t0 = time.perf_counter()
for leg in range(6):
    dynamics.joint_torques(model, q[:, leg], qd[:, leg], qdd[:, leg], a.min_norm_N[:, leg])
dt = time.perf_counter() - t0
print(f"bench dynamics_torques samples_per_s={N / dt:.0f}")

W = a.wrench
t0 = time.perf_counter()
for lo in range(0, N, 1 << 13):
    sl = slice(lo, lo + (1 << 13))
    forces.min_norm_forces(a.feet_body_m[sl], W[sl], support[sl])
dt = time.perf_counter() - t0
print(f"bench dynamics_minnorm samples_per_s={N / dt:.0f}")

# The solver alone on hard states: a sideways shove at every sample, just
# inside what friction can hold (0.9 mu g), so eq 20 leaves the cone.
k = 1000
hard_W = W[:k].copy()
hard_W[:, 1] += rb.total_mass_kg * 0.9 * params.mu * rb.raw["robot"]["gravity_mps2"]
t0 = time.perf_counter()
d = forces.constrained_forces(a.feet_body_m[:k], hard_W, support[:k], mu=params.mu)
dt = time.perf_counter() - t0
print(f"bench dynamics_qp solves_per_s={d.solved.sum() / dt:.0f} solved={int(d.solved.sum())} "
      f"feasible={int(d.feasible.sum())} minnorm_violating_pct={100 * d.min_norm_violations.violated.mean():.1f}")
PYEOF
