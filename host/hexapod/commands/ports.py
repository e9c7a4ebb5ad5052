"""``hexapod ports``: the serial ports the system sees, and which one is the robot."""

from __future__ import annotations

import json

from .. import ports as ports_mod
from ..link import PortNotFound


def register(sub) -> None:
    p = sub.add_parser("ports", help="list serial ports (and the one auto-detection picks)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args) -> int:
    found = ports_mod.list_serial_ports()
    try:
        pick = ports_mod.choose_port(found)
    except PortNotFound as exc:
        pick, why = None, str(exc)
    if args.json:
        print(json.dumps({"ports": [p.__dict__ for p in found], "robot": pick}, indent=2))
        return 0
    if not found:
        print("no serial ports found")
    for p in found:
        mark = "*" if p.device == pick else " "
        ids = f"{p.vid:04x}:{p.pid:04x}" if p.vid is not None and p.pid is not None else "-"
        print(f"{mark} {p.device:<20} {ids:<10} {p.description}")
    print(f"robot: {pick}" if pick else f"robot: not auto-detected ({why})")
    return 0
