"""``hexapod walk``: stand, choose the gait and walk (defaults from robot.toml [gait])."""

from __future__ import annotations

import sys

from .. import ports, robot as robot_mod
from ..link import CommandError, LinkError, clock
from ..stream import WalkParams, walk


def register(sub) -> None:
    p = sub.add_parser("walk", help="stand, then walk a number of gait cycles and wait until it stops")
    p.add_argument("--length-mm", type=float, default=None, help="step length (default robot.toml)")
    p.add_argument("--height-mm", type=float, default=None, help="step height (default robot.toml)")
    p.add_argument("--period-s", type=float, default=None, help="gait cycle period (default robot.toml)")
    p.add_argument("--cycles", type=int, default=3, help="gait cycles, 0 = until Ctrl-C (default 3)")
    p.add_argument("--heading-deg", type=float, default=0.0, help="0 forward, 90 left")
    p.add_argument("--turn-deg", type=float, default=0.0, help="body yaw per gait cycle")
    p.add_argument("--gait", default="tripod", choices=("tripod", "ripple", "wave"))
    p.add_argument("--no-stand", action="store_true", help="do not send 'stand' first")
    p.add_argument("--no-wait", action="store_true", help="return once the walk has started")
    ports.add_port_arguments(p)
    p.add_argument("--no-check", action="store_true", help="skip the firmware/protocol check")
    p.set_defaults(func=run)


def run(args) -> int:
    try:
        params = WalkParams.from_robot(robot_mod.load(), length_mm=args.length_mm, height_mm=args.height_mm,
                                       period_s=args.period_s, cycles=args.cycles,
                                       heading_deg=args.heading_deg, turn_deg=args.turn_deg, gait=args.gait)
        params.command()
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return ports.EXIT_USAGE
    try:
        lk = ports.open_link(args)
    except LinkError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return ports.EXIT_LINK
    with lk:
        ports.warn_if_other_robot(lk, sys.stderr)
        print(f"{params.command()} ({params.gait})", file=sys.stderr)
        try:
            walk(lk, params, stand=not args.no_stand,
                 wait=not args.no_wait and params.cycles > 0,
                 on_event=lambda e: e.kind != "status" and print(f"# {e.text}", flush=True))
            if params.cycles == 0 and not args.no_wait:
                print("walking until Ctrl-C", file=sys.stderr)
                since = clock()
                while lk.wait_event(lambda e: e.kind in ("stopped", "fault", "halt"), 3600.0,
                                    since_t_s=since) is None:
                    pass
        except KeyboardInterrupt:
            return ports.halt_after_interrupt(lk, sys.stderr)
        except CommandError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return ports.EXIT_ERROR_REPLY
        except LinkError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return ports.EXIT_LINK
    return ports.EXIT_OK
