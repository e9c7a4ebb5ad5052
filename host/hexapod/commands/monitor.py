"""``hexapod monitor``: an interactive serial monitor for the firmware.

Line editing and history come from readline (history in ~/.hexapod_history).
Replies print as they come, events (``#`` lines) in another colour on a
terminal; ``!`` alone halts, ``?`` alone asks for a status event, Ctrl-D or
``exit`` leaves.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from pathlib import Path

from .. import ports
from ..link import LinkClosed, LinkError

HISTORY = Path(os.path.expanduser("~")) / ".hexapod_history"
COLOURS = {"event": "\033[36m", "ok": "\033[32m", "error": "\033[31m", "info": "", "end": "\033[0m"}


def register(sub) -> None:
    p = sub.add_parser("monitor", help="interactive serial monitor (line editing, history, events shown apart)")
    ports.add_port_arguments(p)
    p.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for each reply (default 5)")
    p.add_argument("--no-check", action="store_true", help="talk to the port even if it is not our firmware")
    p.set_defaults(func=run)


class _Screen:
    def __init__(self, out, interactive: bool):
        self.out, self.interactive = out, interactive
        self.lock = threading.Lock()
        self.rl = None
        if interactive:
            try:
                import readline
                self.rl = readline
            except ImportError:
                self.rl = None

    def show(self, kind: str, text: str, *, async_: bool = False) -> None:
        with self.lock:
            if self.interactive and self.out.isatty():
                text = f"{COLOURS[kind]}{text}{COLOURS['end'] if COLOURS[kind] else ''}"
                if async_:
                    self.out.write("\r\033[K")
            self.out.write(text + "\n")
            self.out.flush()
            if async_ and self.rl is not None:
                self.rl.redisplay()


def run(args) -> int:
    interactive = sys.stdin.isatty()
    screen = _Screen(sys.stdout, interactive)
    try:
        lk = ports.open_link(args)
    except LinkError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return ports.EXIT_LINK
    if screen.rl is not None:
        try:
            screen.rl.read_history_file(HISTORY)
        except OSError:
            pass
        screen.rl.set_history_length(1000)
    status = ports.EXIT_OK
    with lk:
        if lk.identity:
            screen.show("info", f"connected to {lk.port}: {lk.identity.firmware} {lk.identity.version} "
                        f"protocol {lk.identity.protocol}; '!' halts, Ctrl-D leaves")
        ports.warn_if_other_robot(lk, sys.stderr)
        lk.subscribe(lambda e: screen.show("event", f"# {e.text}", async_=True))
        while True:
            try:
                line = input("> " if interactive else "").strip()
            except EOFError:
                break
            except KeyboardInterrupt:
                lk.halt(0.5)
                continue
            if line in ("exit", "quit"):
                break
            if not line:
                continue
            try:
                if line == "!":
                    lk.halt(0.5)
                    continue
                if line == "?":
                    lk.request_status()
                    continue
                reply = lk.command(line, timeout_s=args.timeout)
            except ValueError as exc:
                screen.show("error", f"not sent: {exc}")
                continue
            except LinkError as exc:
                screen.show("error", f"link: {exc}")
                status = ports.EXIT_LINK
                if isinstance(exc, LinkClosed):
                    break
                continue
            for info in reply.info:
                screen.show("info", f"  {info}")
            screen.show("ok" if reply.ok else "error", reply.line)
        if not interactive:
            time.sleep(0.1)                          # events already on the wire get printed
    if screen.rl is not None:
        try:
            screen.rl.write_history_file(HISTORY)
        except OSError:
            pass
    return status
