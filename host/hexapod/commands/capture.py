"""``hexapod capture``: record a serial force DAQ (and the robot's gait events) to CSV."""

from __future__ import annotations

import signal
import sys
from pathlib import Path

from .. import daq, ports
from ..capture import CaptureStats, run_capture
from ..link import Link, LinkError
from ..stream import ScriptError, parse_script


def register(sub) -> None:
    p = sub.add_parser("capture", help="record DAQ samples to CSV (with --robot, gait phase events too)")
    p.add_argument("--daq", default=None, help="serial port of the DAQ (default $HEXAPOD_DAQ_PORT)")
    p.add_argument("--daq-baud", type=int, default=115200, help="DAQ baud rate (default 115200)")
    p.add_argument("--out", required=True, help="CSV to write (sidecars: .meta.json, .events.csv)")
    p.add_argument("--duration", type=float, default=None, help="seconds to record (default: until Ctrl-C)")
    p.add_argument("--channels", default="6", help="channel count or names, e.g. 6 or LF,LM,LR (default 6)")
    p.add_argument("--cal", default=None, help="calibration TOML: [name] gain = N/unit, offset = N")
    p.add_argument("--tare", action="store_true", help="zero every channel on the first second of data")
    p.add_argument("--tare-s", type=float, default=1.0, help="seconds of data --tare averages (default 1)")
    p.add_argument("--no-counter", action="store_true", help="lines do not start with a sample counter")
    p.add_argument("--no-device-time", action="store_true", help="lines carry no device time")
    p.add_argument("--device-time-unit", default="ms", choices=sorted(daq.DEVICE_TIME_UNITS_S))
    p.add_argument("--robot", default=None, help="robot port: record its # events on the same clock")
    p.add_argument("--port", dest="robot_alias", default=None, help="same as --robot")
    p.add_argument("--baud", type=int, default=115200, help="robot baud rate (default 115200)")
    p.add_argument("--script", default=None, help="with --robot: stream this command script while recording")
    p.add_argument("--quiet", action="store_true", help="no live display")
    p.set_defaults(func=run)



def _sigterm(signum, frame):
    raise KeyboardInterrupt


def run(args) -> int:
    robot_port = args.robot or args.robot_alias
    try:
        cal = daq.load_calibration(args.cal) if args.cal else None
        channels = daq.make_channels(args.channels, cal)
        fmt = daq.LineFormat(len(channels), counter=not args.no_counter, device_time=not args.no_device_time,
                             device_time_unit=args.device_time_unit)
        steps = parse_script(Path(args.script).read_text()) if args.script else None
        if steps and not robot_port:
            raise ValueError("--script needs --robot")
        if args.duration is not None and not args.duration > 0:
            raise ValueError("--duration must be > 0")
        if not Path(args.out).parent.exists():
            raise ValueError(f"folder of {args.out} does not exist")
    except (ValueError, OSError, ScriptError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return ports.EXIT_USAGE
    tty = sys.stderr.isatty()
    last_line = [0.0]

    def show(st: CaptureStats) -> None:
        if args.quiet:
            return
        if tty:
            print("\r" + st.line(), end="", file=sys.stderr, flush=True)
        elif st.elapsed_s - last_line[0] >= 2.0:
            print(st.line(), file=sys.stderr, flush=True)
            last_line[0] = st.elapsed_s

    link = None
    old = signal.signal(signal.SIGTERM, _sigterm)
    try:
        daq_port = ports.resolve_port(args.daq, role="DAQ")
        if robot_port:
            link = Link.open(robot_port, args.baud)
            ports.warn_if_other_robot(link, sys.stderr)
        stats, res = run_capture(daq_port, args.out, channels=channels, fmt=fmt, baud=args.daq_baud,
                                 duration_s=args.duration, tare_s=args.tare_s if args.tare else None,
                                 link=link, steps=steps, display=show)
    except KeyboardInterrupt:
        if tty:
            print(file=sys.stderr)
        print(f"interrupted: {args.out} is complete up to the last whole row", file=sys.stderr)
        return ports.EXIT_INTERRUPTED
    except LinkError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return ports.EXIT_LINK
    finally:
        signal.signal(signal.SIGTERM, old)
        if link is not None:
            link.close()
    if tty and not args.quiet:
        print(file=sys.stderr)
    meta_p, ev_p = daq.sidecar_paths(args.out)
    print(f"{stats.line()}\nwrote {args.out} ({stats.rows} rows), {meta_p.name}, {ev_p.name}", file=sys.stderr)
    if stats.malformed:
        print(f"skipped {stats.malformed} malformed line(s), e.g. {stats.malformed_examples[:3]}", file=sys.stderr)
    if stats.gaps:
        print(f"sample counter: {stats.gaps} gap(s), {stats.lost} sample(s) lost on the DAQ side", file=sys.stderr)
    if res is not None and not res.ok:
        print(f"script line {res.error_lineno}: {res.error.line}", file=sys.stderr)
        return ports.EXIT_ERROR_REPLY
    if stats.ended_by == "disconnected":
        print(f"error: the DAQ disconnected after {stats.elapsed_s:.1f} s; the file ends at the last whole row",
              file=sys.stderr)
        return ports.EXIT_LINK
    return ports.EXIT_OK
