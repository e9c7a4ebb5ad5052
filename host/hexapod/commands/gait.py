"""``hexapod gait``: the float gait reference, as a summary or a CSV of every frame."""

from __future__ import annotations

import json
import sys

import numpy as np

from .. import gait as gait_mod
from .. import robot as robot_mod


def register(sub) -> None:
    p = sub.add_parser("gait", help="simulate a walk with the gait reference (start, N cycles, stop)",
                       description="Runs the float gait reference: start from the stance, walk N cycles, "
                       "stop into the stance. Prints a summary; --csv writes every frame (time, phase, "
                       "foot positions in the body frame, joint angles, velocities, accelerations).")
    p.add_argument("--robot", default=None, help="robot description TOML (default shared/robot.toml)")
    p.add_argument("--gait", choices=sorted(gait_mod.GAITS), default="tripod")
    p.add_argument("--length", type=float, default=None, help="step length, mm ([gait] default)")
    p.add_argument("--height", type=float, default=None, help="step height, mm ([gait] default)")
    p.add_argument("--period", type=float, default=None, help="gait cycle, s ([gait] default)")
    p.add_argument("--heading", type=float, default=0.0, help="walking direction, deg (0 forward, 90 left)")
    p.add_argument("--turn", type=float, default=0.0, help="body yaw per cycle, deg (counter-clockwise +)")
    p.add_argument("--body-height", type=float, default=None, help="body height, mm ([stance] default)")
    p.add_argument("--rate", type=int, default=None, help="frame rate, Hz ([gait] default)")
    p.add_argument("--cycles", type=int, default=2, help="cycles before the stop is requested (default 2)")
    p.add_argument("--csv", default=None, help="write every frame to this CSV file")
    p.add_argument("--json", action="store_true", help="machine-readable summary")
    p.set_defaults(func=run)


def _params(a, rb) -> gait_mod.GaitParams:
    changes = {"gait": a.gait, "heading_deg": a.heading, "turn_deg": a.turn}
    for key, val in (("step_length_mm", a.length), ("step_height_mm", a.height), ("period_s", a.period),
                     ("body_height_mm", a.body_height), ("frame_hz", a.rate)):
        if val is not None:
            changes[key] = val
    return gait_mod.GaitParams.defaults(rb, **changes)


def csv_table(w: gait_mod.Walk) -> tuple[list[str], np.ndarray]:
    """Column names and the (frames, columns) table of a walk."""
    k = np.arange(len(w.joints_deg))
    cyc = w.timing.cycle_frames
    phase = np.where(k > 0, ((k - 1) % cyc) / cyc, 0.0)
    vel, acc = w.joint_rates()
    legs = range(1, w.joints_deg.shape[1] + 1)
    names = ["t_s", "frame", "phase", "support_mask"]
    names += [f"foot{n}_{c}_mm" for n in legs for c in "xyz"]
    names += [f"leg{n}_t{j}_deg" for n in legs for j in (1, 2, 3)]
    names += [f"leg{n}_t{j}_dps" for n in legs for j in (1, 2, 3)]
    names += [f"leg{n}_t{j}_dps2" for n in legs for j in (1, 2, 3)]
    K = len(k)
    table = np.column_stack([w.t_s, k, phase, w.support_mask, w.feet_body_mm.reshape(K, -1),
                             w.joints_deg.reshape(K, -1), vel.reshape(K, -1), acc.reshape(K, -1)])
    return names, table


def run(a) -> int:
    try:
        rb = robot_mod.load(a.robot)
        p = _params(a, rb)
        if a.cycles < 0:
            raise gait_mod.GaitError("bad_param", "--cycles must be >= 0")
        margin = gait_mod.check(p, rb)
        t = gait_mod.timing(p, rb)
        w = gait_mod.walk(p, stop_at_frame=a.cycles * t.cycle_frames + 1, rb=rb)
    except (gait_mod.GaitError, robot_mod.DescriptionError, OSError) as e:
        print(f"hexapod gait: error: {e}", file=sys.stderr)
        return 2
    if a.csv:
        names, table = csv_table(w)
        fmt = ["%.4f", "%d", "%.5f", "%d"] + ["%.4f"] * (len(names) - 4)
        np.savetxt(a.csv, table, delimiter=",", header=",".join(names), comments="", fmt=fmt)
    vel, _ = w.joint_rates()
    summary = {
        "gait": p.gait, "frame_hz": p.frame_hz, "frames_per_step": t.frames_per_step,
        "period_s": t.cycle_frames / p.frame_hz, "duty_factor": t.support_frames / t.cycle_frames,
        "frames": len(w.joints_deg), "stopped_frame": w.stopped_frame, "steps": len(w.events),
        "margin_min_mm": float(w.margins_mm().min()), "margin_check_mm": margin,
        "max_joint_rate_dps": float(np.abs(vel).max()),
        "distance_mm": float(np.hypot(*w.body_xy_mm[-1])), "yaw_deg": float(np.degrees(w.body_yaw_rad[-1])),
    }
    if a.csv:
        summary["csv"] = a.csv
    if a.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"{p.gait}: {t.frames_per_step} frames a step at {p.frame_hz} Hz (cycle {summary['period_s']:.3f} s, "
              f"duty {summary['duty_factor']:.3f}); {summary['steps']} steps, stopped at frame {w.stopped_frame}")
        print(f"stability margin >= {summary['margin_min_mm']:.1f} mm; peak joint rate "
              f"{summary['max_joint_rate_dps']:.0f} deg/s; body moved {summary['distance_mm']:.1f} mm, "
              f"turned {summary['yaw_deg']:.1f} deg")
        if a.csv:
            print(f"wrote {len(w.joints_deg)} frames to {a.csv}")
    return 0
