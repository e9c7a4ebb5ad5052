"""``hexapod simulate``: joint torques and foot forces of a simulated walk (Fig 10)."""

from __future__ import annotations

import sys

from .. import forces
from .. import robot as robot_mod
from .. import simulate as sim_mod


def add_gait_arguments(p, gait_default: str | None = "tripod") -> None:
    """Gait options shared with ``hexapod compare`` (defaults: robot.toml [gait])."""
    p.add_argument("--gait", default=gait_default, choices=sim_mod.GAITS,
                   help=f"gait (default {gait_default or 'the capture, else tripod'})")
    p.add_argument("--length-mm", type=float, default=None, help="step length (default robot.toml)")
    p.add_argument("--height-mm", type=float, default=None, help="step height (default robot.toml)")
    p.add_argument("--period-s", type=float, default=None, help="gait cycle period (default robot.toml)")
    p.add_argument("--heading-deg", type=float, default=None, help="walking direction, 0 forward, 90 left")
    p.add_argument("--turn-deg", type=float, default=None, help="body yaw per gait cycle")
    p.add_argument("--rate-hz", type=float, default=None, help="sample rate (default robot.toml frame rate)")
    p.add_argument("--mu", type=float, default=None, help="foot friction coefficient (default robot.toml [contact])")


def params_from_args(args, rb: robot_mod.Robot) -> sim_mod.GaitParams:
    return sim_mod.GaitParams.from_robot(
        rb, gait=args.gait or "tripod", length_mm=args.length_mm, height_mm=args.height_mm,
        period_s=args.period_s, heading_deg=args.heading_deg, turn_deg=args.turn_deg,
        rate_hz=args.rate_hz, cycles=getattr(args, "cycles", None), mu=args.mu)


def register(sub) -> None:
    p = sub.add_parser("simulate", help="simulate a gait: joint torques, foot forces, stability margin (CSV, plots)")
    add_gait_arguments(p)
    p.add_argument("--cycles", type=int, default=None, help="gait cycles to walk (default 3)")
    p.add_argument("--out", default=None, help="CSV time series to write")
    p.add_argument("--plot", default=None, metavar="DIR", help="write figures (PNG and SVG) into DIR")
    p.add_argument("--robot", default=None, help="robot description TOML (default shared/robot.toml)")
    p.set_defaults(func=run)


def run(args) -> int:
    try:
        rb = robot_mod.load(args.robot)
        params = params_from_args(args, rb)
        a = sim_mod.run(rb, params)
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"simulated {params.describe()}: {len(a.t_s)} samples")
    print(sim_mod.summary(a, rb))
    print(forces.violation_report(a.t_s, a.violations, a.mu))
    if args.out:
        sim_mod.write_csv(a, rb, args.out, [f"hexapod simulate {params.describe()}",
                                            f"robot {rb.path} sha256 {rb.sha256}"])
        print(f"wrote {args.out}", file=sys.stderr)
    if args.plot:
        for path in sim_mod.plot_all(a, rb, args.plot):
            print(f"wrote {path}", file=sys.stderr)
    return 0
