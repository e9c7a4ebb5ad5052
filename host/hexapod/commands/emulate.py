"""``hexapod emulate``: run the emulated robot (firmware ELF in simavr + virtual servos)."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from .. import emulator as emu_mod

FAULT_KINDS = ("noreply", "corrupt", "late", "wrongid", "overload", "overheat")


def register(sub) -> None:
    p = sub.add_parser("emulate", help="run the emulated robot; prints the serial port (pty) to open")
    pace = p.add_mutually_exclusive_group()
    pace.add_argument("--realtime", dest="fast", action="store_false", default=False,
                      help="emulated time follows the wall clock (default)")
    pace.add_argument("--fast", dest="fast", action="store_true", help="run as fast as the PC can")
    p.add_argument("--bus-log", metavar="FILE", help="log every bus packet: time_us, tx|rx, bytes in hex")
    p.add_argument("--fault", metavar="ID:KIND", action="append", default=[],
                   help=f"virtual-servo fault at start, KIND one of {', '.join(FAULT_KINDS)} (repeatable)")
    p.add_argument("--elf", metavar="PATH", help="firmware ELF (default: the build's hexapod.elf)")
    p.add_argument("--link", metavar="PATH", help="also make a symlink PATH -> the pty")
    p.add_argument("--duration", type=float, metavar="S", help="stop after S wall-clock seconds")
    p.set_defaults(func=run)


def _check_fault(spec: str) -> str | None:
    sid, sep, kind = spec.partition(":")
    if not sep or not sid.isdigit() or not 0 <= int(sid) <= 253 or kind not in FAULT_KINDS:
        return f"bad --fault {spec!r}: want ID:KIND with ID 0..253 and KIND one of {', '.join(FAULT_KINDS)}"
    return None


def run(args) -> int:
    for spec in args.fault:
        err = _check_fault(spec)
        if err:
            print(f"hexapod emulate: {err}", file=sys.stderr)
            return 2
    emu = emu_mod.Emulator(args.elf, fast=args.fast, bus_log=args.bus_log, faults=tuple(args.fault))
    try:
        port = emu.start()
    except emu_mod.EmulatorError as e:
        print(f"hexapod emulate: {e}", file=sys.stderr)
        return 1
    link = Path(args.link) if args.link else None
    try:
        if link:
            if link.is_symlink() or link.exists():
                link.unlink()
            os.symlink(port, link)
        print(port, flush=True)
        print(f"emulated robot running ({'fast' if args.fast else 'real time'}); Ctrl-C stops it",
              file=sys.stderr, flush=True)
        end = time.monotonic() + args.duration if args.duration else None
        while emu.running and (end is None or time.monotonic() < end):
            time.sleep(0.1)
    except KeyboardInterrupt:
        pass
    finally:
        stats = emu.stop()
        if link and link.is_symlink():
            link.unlink()
    if stats:
        print(f"emulated {stats['t_us'] / 1e6:.2f} s, stack high water {stats['stack_max']} bytes, "
              f"{stats['resets']} resets", file=sys.stderr)
    return 0
