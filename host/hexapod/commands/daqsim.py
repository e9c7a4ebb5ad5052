"""``hexapod daqsim``: a simulated force DAQ on a pseudo-terminal (prints its path)."""

from __future__ import annotations

import sys
import time

from .. import daqsim


def register(sub) -> None:
    p = sub.add_parser("daqsim", help="simulated serial force DAQ on a pseudo-terminal, for trying capture")
    p.add_argument("--rate", type=float, default=1000.0, help="samples per second (default 1000)")
    p.add_argument("--channels", type=int, default=6, help="force channels (default 6)")
    p.add_argument("--baud", type=int, default=1_000_000,
                   help="line rate it paces itself to, 0 = as fast as the reader takes (default 1000000)")
    p.add_argument("--no-counter", action="store_true", help="no sample counter column")
    p.add_argument("--no-device-time", action="store_true", help="no device time column")
    p.add_argument("--gap-every", type=int, default=0, help="skip --gap-len samples every N (0 = never)")
    p.add_argument("--gap-len", type=int, default=3)
    p.add_argument("--garbage-every", type=int, default=0, help="a garbage line after every N samples")
    p.add_argument("--disconnect-after", type=float, default=None, help="close the port after S seconds")
    p.add_argument("--count", type=int, default=None, help="stop sending after N samples")
    p.add_argument("--duration", type=float, default=None, help="exit after S seconds (default: Ctrl-C)")
    p.add_argument("--write-cal", metavar="FILE", default=None,
                   help="write the simulated cells' calibration (TOML for capture --cal) and go on")
    p.set_defaults(func=run)


def calibration_toml(channels: int) -> str:
    """The calibration that turns the simulator's counts back into newtons."""
    off = -daqsim.ZERO_COUNTS * daqsim.GAIN_N_PER_COUNT
    return "".join(f"[ch{i + 1}]\ngain = {daqsim.GAIN_N_PER_COUNT}\noffset = {off}\n\n" for i in range(channels))


def run(args) -> int:
    try:
        sim = daqsim.DaqSim(args.rate, args.channels, counter=not args.no_counter,
                            device_time=not args.no_device_time, baud=args.baud or None,
                            gap_every=args.gap_every, gap_len=args.gap_len, garbage_every=args.garbage_every,
                            disconnect_after_s=args.disconnect_after, count=args.count)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.write_cal:
        with open(args.write_cal, "w") as f:
            f.write(calibration_toml(args.channels))
    path = sim.start()
    print(f"daqsim: {path}", flush=True)
    t0 = time.monotonic()
    try:
        while not sim.disconnected.is_set():
            if args.duration is not None and time.monotonic() - t0 >= args.duration:
                break
            time.sleep(0.05)
    except KeyboardInterrupt:
        pass
    finally:
        sim.stop()
    s = sim.stats
    print(f"daqsim: sent {s.sent} dropped {s.dropped} skipped {s.skipped} garbage {s.garbage}"
          f"{' (disconnected)' if sim.disconnected.is_set() else ''}", file=sys.stderr, flush=True)
    return 0
