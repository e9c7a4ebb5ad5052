"""The ``hexapod`` command-line tool.

Each module in :mod:`hexapod.commands` adds its subcommands through a
``register(subparsers)`` function; a subcommand's handler takes the parsed
arguments and returns the exit status.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from . import __version__, commands


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="hexapod",
        description="Host tool for the PhantomX AX-12 hexapod: kinematics, gaits, "
        "dynamics, the robot link, DAQ capture and the emulated robot.",
    )
    ap.add_argument("--version", action="version", version=f"hexapod {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    for mod in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if mod.name.startswith("_"):
            continue
        importlib.import_module(f"{commands.__name__}.{mod.name}").register(sub)
    return ap


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    if not getattr(args, "func", None):
        ap.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
