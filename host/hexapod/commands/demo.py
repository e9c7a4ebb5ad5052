"""``hexapod demo``: the main job in one command (``make demo``)."""

from __future__ import annotations

import sys
from pathlib import Path

from .. import demo as demo_mod


def register(sub) -> None:
    p = sub.add_parser(
        "demo", help="walk the robot (emulated unless --port), record its phases, model the gait",
        description="Starts the emulated robot (or uses --port), streams stand, a few tripod "
                    "cycles and stop while recording the '# phase' events, runs the dynamics "
                    "and foot-force analysis of the same gait, writes CSVs and figures into "
                    "--out and prints a summary.")
    p.add_argument("--port", default=None, help="a real robot's serial port (default: the emulated robot)")
    p.add_argument("--baud", type=int, default=115200)
    p.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    p.add_argument("--cycles", type=int, default=3, help="tripod cycles to walk (1..20, default 3)")
    p.add_argument("--length", type=float, default=None, dest="length_mm",
                   help="step length, mm (default robot.toml)")
    p.add_argument("--height", type=float, default=None, dest="height_mm",
                   help="step height, mm (default robot.toml)")
    p.add_argument("--period", type=float, default=None, dest="period_s",
                   help="gait cycle period, s (default robot.toml)")
    p.add_argument("--fast", action="store_true",
                   help="run the emulator as fast as possible instead of in real time")
    p.set_defaults(func=run)


def run(args) -> int:
    cfg = demo_mod.DemoConfig(out_dir=Path(args.out), port=args.port, baud=args.baud,
                              cycles=args.cycles, length_mm=args.length_mm,
                              height_mm=args.height_mm, period_s=args.period_s, fast=args.fast)
    try:
        result = demo_mod.run(cfg)
    except demo_mod.DemoError as exc:
        print(f"demo: {exc}", file=sys.stderr)
        return 1
    print(demo_mod.format_summary(result))
    return 1 if result.errors else 0
