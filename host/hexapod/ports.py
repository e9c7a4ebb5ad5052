"""Serial ports: listing, auto-detection, and the ``--port``/``--baud`` options.

The ArbotiX-M is reached through an FTDI cable or XBee adapter, so a robot is
auto-detected as the one FTDI-like USB serial port; ``$HEXAPOD_PORT`` (and
``$HEXAPOD_DAQ_PORT`` for the DAQ) override the search.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from serial.tools import list_ports

from .link import DEFAULT_BAUD, PortNotFound

#: USB vendor IDs of the serial bridges the robot is usually behind.
FTDI_VID = 0x0403
USB_SERIAL_WORDS = ("ftdi", "ft232", "usb serial", "usb-serial", "uart", "ch340", "cp210")


@dataclass(frozen=True)
class PortInfo:
    device: str
    description: str
    hwid: str
    vid: int | None
    pid: int | None
    serial_number: str | None

    @property
    def is_usb_serial(self) -> bool:
        if self.vid is not None:
            return True
        text = f"{self.description} {self.hwid}".lower()
        return any(w in text for w in USB_SERIAL_WORDS)

    @property
    def looks_like_robot(self) -> bool:
        return self.vid == FTDI_VID or "ftdi" in f"{self.description} {self.hwid}".lower()


def list_serial_ports() -> list[PortInfo]:
    """Every serial port the OS reports, sorted by device name."""
    out = [PortInfo(p.device, p.description or "", p.hwid or "", p.vid, p.pid, p.serial_number)
           for p in list_ports.comports()]
    return sorted(out, key=lambda p: p.device)


def choose_port(ports: list[PortInfo], role: str = "robot") -> str:
    """The single likely port for ``role``, or PortNotFound naming the candidates."""
    usb = [p for p in ports if p.is_usb_serial]
    likely = [p for p in usb if p.looks_like_robot] if role == "robot" else usb
    for group in (likely, usb):
        if len(group) == 1:
            return group[0].device
        if len(group) > 1:
            names = ", ".join(p.device for p in group)
            raise PortNotFound(f"several serial ports could be the {role} ({names}): pass --port")
    raise PortNotFound(f"no USB serial port found for the {role}: plug it in or pass --port "
                       "(`hexapod ports` lists what the system sees)")


def resolve_port(port: str | None, role: str = "robot") -> str:
    """``port`` if given, else the environment's, else auto-detection."""
    if port:
        return port
    env = os.environ.get("HEXAPOD_PORT" if role == "robot" else "HEXAPOD_DAQ_PORT")
    if env:
        return env
    return choose_port(list_serial_ports(), role)


def add_port_arguments(parser, *, default_baud: int = DEFAULT_BAUD, role: str = "robot") -> None:
    """The ``--port`` and ``--baud`` options every link command has."""
    env = "HEXAPOD_PORT" if role == "robot" else "HEXAPOD_DAQ_PORT"
    parser.add_argument("--port", default=None,
                        help=f"serial port of the {role} (default ${env}, else auto-detect)")
    parser.add_argument("--baud", type=int, default=default_baud,
                        help=f"baud rate (default {default_baud})")


#: Exit statuses of the link commands.
EXIT_OK, EXIT_ERROR_REPLY, EXIT_USAGE, EXIT_LINK, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


def open_link(args, *, check: bool | None = None):
    """A :class:`~hexapod.link.Link` from ``--port``/``--baud`` (and ``--no-check``)."""
    from .link import Link

    port = resolve_port(getattr(args, "port", None))
    do_check = (not getattr(args, "no_check", False)) if check is None else check
    lk = Link.open(port, args.baud, check=do_check,
                   reply_timeout_s=getattr(args, "timeout", None) or 2.0)
    return lk


def halt_after_interrupt(lk, stream) -> int:
    """Ctrl-C while the robot moves: send ``!``, say whether it halted, return the exit status."""
    ev = lk.halt(0.5)
    print(f"interrupted: sent '!' ({'robot halted' if ev else 'no # halt event seen'})", file=stream)
    return EXIT_INTERRUPTED


def warn_if_other_robot(lk, stream) -> None:
    """The firmware was built from another robot description: say so, do not refuse."""
    from . import robot as robot_mod

    if lk.identity is None:
        return
    sha = robot_mod.load().sha256
    if not lk.identity.matches_robot(sha):
        print(f"warning: firmware on {lk.port} was built from robot description {lk.identity.robot_sha8}, "
              f"this host has {sha[:8]} (rebuild and flash, or use the matching robot.toml)", file=stream)
