"""``hexapod stream FILE``: a command script, each line acknowledged, stop at the first error."""

from __future__ import annotations

import sys
from pathlib import Path

from .. import ports
from ..link import LinkError
from ..stream import MAX_WINDOW, ScriptError, parse_script, stream_script


def register(sub) -> None:
    p = sub.add_parser("stream", help="stream a script of firmware commands (comments, blank lines, wait S)")
    p.add_argument("file", help="script file, '-' for stdin")
    ports.add_port_arguments(p)
    p.add_argument("--window", type=int, default=1,
                   help=f"commands in flight (1..{MAX_WINDOW}, default 1: each acknowledged before the next)")
    p.add_argument("--timeout", type=float, default=2.0, help="seconds to wait for each reply (default 2)")
    p.add_argument("--heartbeat", type=float, default=0.5,
                   help="during waits send '?' this often, seconds (0 = never; default 0.5)")
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.add_argument("--no-check", action="store_true", help="skip the firmware/protocol check")
    p.set_defaults(func=run)


def run(args) -> int:
    try:
        text = sys.stdin.read() if args.file == "-" else Path(args.file).read_text()
        steps = parse_script(text)
    except OSError as exc:
        print(f"error: cannot read {args.file}: {exc.strerror}", file=sys.stderr)
        return ports.EXIT_USAGE
    except ScriptError as exc:
        print(f"error: {args.file}: {exc} (nothing sent)", file=sys.stderr)
        return ports.EXIT_USAGE
    if not 1 <= args.window <= MAX_WINDOW:
        print(f"error: --window must be 1..{MAX_WINDOW}", file=sys.stderr)
        return ports.EXIT_USAGE
    out = sys.stderr

    def progress(done, total, step, reply):
        if args.quiet:
            return
        what = step.command if step.command else f"wait {step.wait_s:g}"
        res = reply.line if reply is not None else "done"
        print(f"[{done}/{total}] line {step.lineno}: {what} -> {res}", file=out, flush=True)

    def event(e):
        if e.kind != "status" and not args.quiet:
            print(f"# {e.text}", file=out, flush=True)

    try:
        lk = ports.open_link(args)
    except LinkError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return ports.EXIT_LINK
    with lk:
        ports.warn_if_other_robot(lk, sys.stderr)
        try:
            res = stream_script(lk, steps, window=args.window, on_progress=progress, on_event=event,
                                heartbeat_s=args.heartbeat, reply_timeout_s=args.timeout)
        except KeyboardInterrupt:
            return ports.halt_after_interrupt(lk, sys.stderr)
        except LinkError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return ports.EXIT_LINK
    if not res.ok:
        print(f"error: {args.file} line {res.error_lineno}: {res.error.line} "
              f"({res.acked} of {res.sent} commands acknowledged; stopped)", file=sys.stderr)
        return ports.EXIT_ERROR_REPLY
    if not args.quiet:
        print(f"ok: {res.acked} commands acknowledged", file=out)
    return ports.EXIT_OK
