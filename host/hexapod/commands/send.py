"""``hexapod send CMD...``: one command, its reply, exit status 1 on ``error``."""

from __future__ import annotations

import sys

from .. import ports
from ..link import LinkError


def register(sub) -> None:
    p = sub.add_parser("send", help="send one command to the robot and print the reply")
    p.add_argument("words", nargs="+", metavar="CMD", help="the command, e.g. hexapod send walk 50 30 2 3")
    ports.add_port_arguments(p)
    p.add_argument("--timeout", type=float, default=2.0, help="seconds to wait for the reply (default 2)")
    p.add_argument("--no-check", action="store_true", help="skip the firmware/protocol check")
    p.set_defaults(func=run)


def run(args) -> int:
    line = " ".join(args.words)
    try:
        with ports.open_link(args) as lk:
            ports.warn_if_other_robot(lk, sys.stderr)
            lk.subscribe(lambda e: print(f"# {e.text}", file=sys.stderr, flush=True))
            if line == "!":
                ev = lk.halt()
                print("# halt" if ev else "no '# halt' event", file=sys.stderr)
                return ports.EXIT_OK if ev else ports.EXIT_ERROR_REPLY
            reply = lk.command(line, timeout_s=args.timeout)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return ports.EXIT_USAGE
    except LinkError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return ports.EXIT_LINK
    for info in reply.info:
        print(f"  {info}")
    print(reply.line)
    return ports.EXIT_OK if reply.ok else ports.EXIT_ERROR_REPLY
