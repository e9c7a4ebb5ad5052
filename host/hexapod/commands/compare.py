"""``hexapod compare``: measured foot forces against the simulated gait (Fig 14)."""

from __future__ import annotations

import json
import sys

from .. import compare as cmp_mod
from .. import robot as robot_mod
from .. import simulate as sim_mod
from . import simulate as sim_cmd


def register(sub) -> None:
    p = sub.add_parser("compare", help="compare a force capture with the simulated gait (RMSE, peak, correlation)")
    p.add_argument("measured", help="capture CSV (hexapod capture/import); sidecars .events.csv, .meta.json")
    p.add_argument("--map", action="append", default=[], metavar="CHANNEL=LEG",
                   help="leg of a channel, e.g. ch1=LF or ch1=1 (repeatable; leg-named channels map themselves)")
    p.add_argument("--align", default="auto", choices=("auto", "events", "xcorr"),
                   help="phase events when recorded (auto), or cross-correlation")
    p.add_argument("--forces", default="minnorm", choices=("minnorm", "qp"),
                   help="simulated distribution: eq 20 (minnorm) or the friction-cone QP")
    sim_cmd.add_gait_arguments(p, gait_default=None)
    p.add_argument("--plot", default=None, metavar="DIR", help="write measured-vs-simulated figures (PNG, SVG)")
    p.add_argument("--json", action="store_true", help="machine-readable metrics")
    p.add_argument("--robot", default=None, help="robot description TOML (default shared/robot.toml)")
    p.set_defaults(func=run)


def _mapping(items: list[str]) -> dict[str, str]:
    out = {}
    for it in items:
        ch, sep, leg = it.partition("=")
        if not sep or not ch or not leg:
            raise ValueError(f"--map {it!r}: expected CHANNEL=LEG, e.g. ch1=LF")
        out[ch] = leg
    return out


def _recorded_gait(meta: dict) -> dict:
    """Gait parameters the capture's metadata names (the first walk)."""
    g = meta.get("gait") or {}
    walks = g.get("walks") or []
    w = walks[0] if walks else {}
    return {"gait": g.get("gait"), "length_mm": w.get("length_mm"), "height_mm": w.get("height_mm"),
            "period_s": w.get("period_s"), "heading_deg": w.get("heading_deg"), "turn_deg": w.get("turn_deg")}


def run(args) -> int:
    try:
        rb = robot_mod.load(args.robot)
        meas = cmp_mod.load_measured(args.measured, rb, _mapping(args.map))
        rec = _recorded_gait(meas.meta)
        for k, v in rec.items():
            if getattr(args, k, None) is None and v is not None:
                setattr(args, k, v)
        params = sim_cmd.params_from_args(args, rb)
        cycle = sim_mod.steady_cycle(rb, params, use_qp=args.forces == "qp")
        res = cmp_mod.compare(meas, cycle, method=args.align)
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps({
            "method": res.method, "offset_s": res.offset_s, "window_s": res.window_s,
            "gait": params.describe(),
            "legs": [{"leg": r.leg + 1, "name": rb.legs[r.leg].name, "channel": r.channel, "rmse_N": r.rmse_N,
                      "peak_error_N": r.peak_error_N, "peak_measured_N": r.peak_measured_N,
                      "peak_simulated_N": r.peak_simulated_N, "correlation": r.correlation,
                      "timing_offset_s": r.timing_offset_s} for r in res.legs],
        }, indent=2))
    else:
        print(f"simulated: {params.describe()}")
        print(cmp_mod.report(res, rb))
    if args.plot:
        from .. import plots
        for r in res.legs:
            name = rb.legs[r.leg].name
            for path in plots.measured_vs_simulated(
                    res.t_s, res.measured_N[r.leg], res.simulated_N[r.leg],
                    f"leg {r.leg + 1} {name}: measured ({r.channel}) vs simulated; rmse {r.rmse_N:.2f} N, "
                    f"r {r.correlation:.2f}", args.plot, f"compare_leg{r.leg + 1}"):
                print(f"wrote {path}", file=sys.stderr)
    return 0
