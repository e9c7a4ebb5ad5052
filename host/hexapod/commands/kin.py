"""``hexapod ik`` and ``hexapod fk``: the float reference answer for one leg.

``hexapod ik X Y Z`` takes a foot target in the leg frame {0} of eq 2 (mm);
with ``--leg N`` (1..6) the target is in the body frame {B} and goes through
the body transform first, and the servo ticks of that leg are shown too.
``hexapod fk T1 T2 T3`` takes joint angles in degrees. ``--json`` prints one
object. An unreachable target (or angles outside the joint limits) exits
with status 1 and says why.
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np

from .. import kinematics as kin_mod
from .. import robot as robot_mod


def register(sub) -> None:
    p = sub.add_parser("ik", help="inverse kinematics of one leg (float reference)")
    p.add_argument("x", type=float, help="foot x, mm")
    p.add_argument("y", type=float, help="foot y, mm")
    p.add_argument("z", type=float, help="foot z, mm")
    _common(p, "the target is in the body frame {B} for this leg (1..6); also prints its servo ticks")
    p.set_defaults(func=run_ik)

    p = sub.add_parser("fk", help="forward kinematics of one leg, eq 2 (float reference)")
    p.add_argument("t1", type=float, help="coxa angle, deg")
    p.add_argument("t2", type=float, help="femur angle, deg")
    p.add_argument("t3", type=float, help="tibia angle, deg")
    _common(p, "also give the foot in the body frame {B} and the ticks for this leg (1..6)")
    p.set_defaults(func=run_fk)


def _common(p, leg_help: str) -> None:
    p.add_argument("--leg", type=int, default=None, metavar="N", help=leg_help)
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("--robot", default=None, help="robot description TOML (default shared/robot.toml)")


def _setup(args):
    """(Kinematics, leg index or None) or an error message."""
    for name in ("x", "y", "z", "t1", "t2", "t3"):
        v = getattr(args, name, None)
        if v is not None and not math.isfinite(v):
            return None, f"{name} must be a finite number"
    try:
        km = kin_mod.Kinematics(robot_mod.load(args.robot))
    except (OSError, robot_mod.DescriptionError, ValueError) as e:
        return None, f"robot description: {e}"
    if args.leg is not None and not 1 <= args.leg <= len(km.robot.legs):
        return None, f"--leg must be 1..{len(km.robot.legs)}, not {args.leg}"
    return (km, None if args.leg is None else args.leg - 1), None


def _fail(args, out: dict, reason: str) -> int:
    out.update({"ok": False, "reason": reason})
    if args.json:
        print(json.dumps(out))
    else:
        print(f"{args.command}: {reason}", file=sys.stderr)
    return 1


def _reach_reason(km: kin_mod.Kinematics, foot_leg: np.ndarray, angles: np.ndarray | None) -> str:
    x, y, z = foot_leg
    r = math.hypot(x, y) - km.coxa_mm
    d = math.hypot(r, z)
    inner, outer = km.reach_mm
    if d > outer:
        return f"unreachable: out of reach, {d:.2f} mm from the femur joint > femur + tibia = {outer:.1f} mm"
    if d < inner:
        return f"unreachable: out of reach, {d:.2f} mm from the femur joint < |femur - tibia| = {inner:.1f} mm"
    return _limit_reason(km, angles) if angles is not None else "unreachable: outside the joint limits"


def _limit_reason(km: kin_mod.Kinematics, angles) -> str:
    names = ("coxa", "femur", "tibia")
    bad = [f"{n} {a:.2f} deg not in [{lo:g}, {hi:g}]"
           for n, a, (lo, hi) in zip(names, angles, km.limits_deg) if not lo <= a <= hi]
    return "outside the joint limits: " + ", ".join(bad)


def run_ik(args) -> int:
    setup, err = _setup(args)
    out: dict = {"target_mm": [args.x, args.y, args.z]}
    if err:
        return _fail(args, out, err)
    km, leg = setup
    target = np.array([args.x, args.y, args.z])
    foot_leg = km.body_to_leg(leg, target) if leg is not None else target
    out["frame"] = "body" if leg is not None else "leg"
    if leg is not None:
        out["leg"] = leg + 1
        out["foot_leg_mm"] = [round(float(v), 4) for v in foot_leg]
    res = km.ik(foot_leg)
    status = int(res.status)
    out["status"] = kin_mod.STATUS_NAMES[status]
    if status != kin_mod.OK:
        angles = km.ik(foot_leg, check_limits=False).angles_deg if status == kin_mod.JOINT_LIMIT else None
        return _fail(args, out, _reach_reason(km, foot_leg, angles))
    angles = res.angles_deg
    out["angles_deg"] = [round(float(a), 4) for a in angles]
    if leg is not None:
        ticks, tst = km.joints_to_ticks(leg, angles)
        if int(tst) != kin_mod.OK:
            return _fail(args, out, f"servo ticks {ticks.tolist()} outside the servo range")
        out["ticks"] = [int(t) for t in ticks]
    out["ok"] = True
    if args.json:
        print(json.dumps(out))
        return 0
    where = f"leg {leg + 1} body-frame target" if leg is not None else "leg-frame target"
    print(f"{where} ({args.x:g}, {args.y:g}, {args.z:g}) mm")
    if leg is not None:
        print("  in the leg frame: ({:.3f}, {:.3f}, {:.3f}) mm".format(*foot_leg))
    print("  t1 {:.3f}  t2 {:.3f}  t3 {:.3f} deg".format(*angles))
    if leg is not None:
        print("  ticks coxa {} femur {} tibia {}".format(*out["ticks"]))
    return 0


def run_fk(args) -> int:
    setup, err = _setup(args)
    angles = np.array([args.t1, args.t2, args.t3])
    out: dict = {"angles_deg": [args.t1, args.t2, args.t3]}
    if err:
        return _fail(args, out, err)
    km, leg = setup
    if not bool(km.within_limits(angles)):
        out["status"] = kin_mod.STATUS_NAMES[kin_mod.JOINT_LIMIT]
        return _fail(args, out, _limit_reason(km, angles))
    foot = km.fk(angles)
    out["foot_mm"] = [round(float(v), 4) for v in foot]
    out["frame"] = "leg"
    if leg is not None:
        out["leg"] = leg + 1
        out["foot_body_mm"] = [round(float(v), 4) for v in km.leg_to_body(leg, foot)]
        ticks, tst = km.joints_to_ticks(leg, angles)
        if int(tst) != kin_mod.OK:
            return _fail(args, out, f"servo ticks {ticks.tolist()} outside the servo range")
        out["ticks"] = [int(t) for t in ticks]
    out["status"] = "ok"
    out["ok"] = True
    if args.json:
        print(json.dumps(out))
        return 0
    print("t1 {:g}  t2 {:g}  t3 {:g} deg".format(*angles))
    print("  foot in the leg frame: ({:.3f}, {:.3f}, {:.3f}) mm".format(*foot))
    if leg is not None:
        print("  leg {} in the body frame: ({:.3f}, {:.3f}, {:.3f}) mm".format(leg + 1, *out["foot_body_mm"]))
        print("  ticks coxa {} femur {} tibia {}".format(*out["ticks"]))
    return 0
