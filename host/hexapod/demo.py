"""The main job in one run: walk the robot, record its gait phases, analyse the gait.

:func:`run` starts the emulated robot unless a port is given, streams a short
script (stand, a few tripod cycles, stop) over the robot link while recording
every ``# phase`` event on the host clock, runs the dynamics and foot-force
analysis for the same gait, and writes everything into one folder:

- ``script.txt``     the commands streamed
- ``phases.csv``     the recorded phase events (host time, firmware time, step, support legs)
- ``simulation.csv`` the model of the same gait: joints, torques, foot forces, margin
- ``*.png, *.svg``   foot forces (the paper's Fig 10), joint torques, foot paths
- ``summary.json``   the numbers :func:`format_summary` prints
- ``bus.log``        every servo-bus packet (emulated robot only)

The emulator is always stopped, also on errors and Ctrl-C.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from . import emulator as emu_mod
from . import robot as robot_mod
from . import simulate, stream
from .link import Event, Link, LinkError, clock

#: Instruction byte of a Dynamixel SYNC_WRITE (one control frame).
SYNC_WRITE = "83"
#: Extra wall time allowed for a walk to end after its last planned step.
SETTLE_S = 10.0


class DemoError(RuntimeError):
    """The demo could not run; the message says why and what to do."""


@dataclass(frozen=True)
class DemoConfig:
    out_dir: Path
    port: str | None = None              #: None: start the emulated robot
    baud: int = 115200
    cycles: int = 3
    length_mm: float | None = None       #: None: robot.toml [gait]
    height_mm: float | None = None
    period_s: float | None = None
    fast: bool = False                   #: emulator as fast as possible instead of real time
    stand_s: float = 2.0                 #: pause after `stand` before walking


@dataclass
class DemoResult:
    out_dir: str
    target: str                          #: "emulator" or the port
    firmware: str
    walk: dict
    commands_sent: int
    commands_ok: int
    errors: list[str]
    control_frames: int | None           #: SYNC_WRITE packets on the bus (emulator only)
    emulated_s: float | None             #: emulated time the emulator ran
    phase_events: int
    phase_period_s: float | None         #: measured time between lift-offs (firmware clock)
    model_phase_period_s: float          #: the same in the gait model
    peak_force_N: dict[str, float]       #: peak normal foot force per leg (constrained QP)
    peak_force_min_norm_N: dict[str, float]
    min_margin_mm: float
    elapsed_s: float
    files: list[str] = field(default_factory=list)


def demo_script(params: stream.WalkParams, stand_s: float) -> str:
    """The script streamed to the robot: stand, walk the cycles, stop."""
    walking = stream.WalkParams(**{**params.as_dict(), "cycles": 0})   # walk until `stop`
    return "\n".join([
        f"# hexapod demo: stand, {params.cycles} {params.gait} cycles, stop",
        "stand",
        f"wait {stand_s:g}",
        f"gait {params.gait}",
        walking.command(),
        f"wait {params.cycles * params.period_s:g}",
        "stop",
        "",
    ])


def count_sync_writes(bus_log: Path) -> int:
    """Control frames in an emulator bus log (lines `t_us tx FF FF FE LEN 83 ...`)."""
    n = 0
    with open(bus_log) as f:
        for line in f:
            w = line.split()
            if len(w) > 6 and w[1] == "tx" and w[4] == "FE" and w[6] == SYNC_WRITE:
                n += 1
    return n


def write_phases(path: Path, events: list[Event], t0_s: float) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["host_t_s", "fw_t_ms", "step", "support"])
        for e in events:
            w.writerow([f"{e.host_t_s - t0_s:.4f}", e.fields.get("t_ms", ""),
                        e.fields.get("step", ""), e.fields.get("support", "")])


def measured_phase_period_s(events: list[Event], n_legs: int) -> float | None:
    """Median firmware time between lift-offs (a support change that lifts a leg)."""
    before = frozenset(range(1, n_legs + 1))        # the walk starts from standing
    lifts_ms = []
    for e in events:
        if "t_ms" not in e.fields or "support" not in e.fields:
            continue
        now = frozenset(int(c) for c in e.fields["support"] if c.isdigit())
        if before - now:
            lifts_ms.append(float(e.fields["t_ms"]))
        before = now
    if len(lifts_ms) < 2:
        return None
    return float(np.median(np.diff(lifts_ms))) / 1000.0


def simulate_walk(rb: robot_mod.Robot, params: stream.WalkParams):
    """The dynamics and foot-force analysis of the walk the robot is sent."""
    gp = simulate.GaitParams.from_robot(rb, gait=params.gait, length_mm=params.length_mm,
                                        height_mm=params.height_mm, period_s=params.period_s,
                                        cycles=params.cycles)
    return simulate.run(rb, gp)


def write_model(rb: robot_mod.Robot, a, params: stream.WalkParams, out: Path) -> list[Path]:
    """simulation.csv and the figures (foot forces, joint torques, foot paths)."""
    csv_path = out / "simulation.csv"
    simulate.write_csv(a, rb, csv_path, [f"hexapod demo model: {json.dumps(params.as_dict())}",
                                         f"robot {rb.path} sha256 {rb.sha256}"])
    return [csv_path, *simulate.plot_all(a, rb, out)]


def peak_normal_N(forces_N: np.ndarray) -> list[float]:
    """Largest normal (z) foot force of each leg over the run."""
    return [float(v) for v in np.nanmax(forces_N[:, :, 2], axis=0)]


def model_phase_period_s(a) -> float:
    """Median time between lift-offs in the simulated support flags."""
    lift = np.any(a.support[:-1] & ~a.support[1:], axis=1)
    t = a.t_s[1:][lift]
    return float(np.median(np.diff(t))) if t.size > 1 else float("nan")


def _stream(link: Link, script: str, events: list[Event], params: stream.WalkParams):
    steps = stream.parse_script(script)

    def on_event(e: Event) -> None:
        if e.kind == "phase":
            events.append(e)

    started = clock()
    res = stream.stream_script(link, steps, on_event=on_event,
                               reply_timeout_s=max(2.0, params.period_s + 2.0))
    errors = [f"line {res.error_lineno}: {res.error.line}"] if res.error else []
    if not errors:
        # `stop` finishes the step, slows down over a cycle and steps into the
        # stance; the walk is over at `# stopped`.
        ev = link.wait_event(lambda e: e.kind in ("stopped", "fault", "halt"),
                             2 * params.period_s + SETTLE_S, since_t_s=started)
        if ev is None:
            errors.append("the robot did not report '# stopped' after 'stop'")
        elif ev.kind != "stopped":
            errors.append(f"walk ended by '# {ev.text}'")
    return res, errors, started


def run(cfg: DemoConfig, *, log=print) -> DemoResult:
    """Run the whole demo (see the module docstring); raises DemoError."""
    t_start = time.monotonic()
    rb = robot_mod.load()
    params = stream.WalkParams.from_robot(rb, length_mm=cfg.length_mm, height_mm=cfg.height_mm,
                                          period_s=cfg.period_s, cycles=cfg.cycles)
    if not 1 <= cfg.cycles <= 20:
        raise DemoError(f"cycles must be 1..20, got {cfg.cycles}")
    try:
        script = demo_script(params, cfg.stand_s)
    except ValueError as exc:
        raise DemoError(f"bad walk parameters: {exc}") from None
    # Model first: parameters the model refuses never reach the robot.
    try:
        model = simulate_walk(rb, params)
    except ValueError as exc:
        raise DemoError(f"the gait model refuses these parameters: {exc}") from None

    out = Path(cfg.out_dir)
    if out.exists() and not out.is_dir():
        raise DemoError(f"--out {out} exists and is not a folder")
    events: list[Event] = []
    emu, emu_stats = None, None
    bus_log = out / "bus.log"
    try:
        if cfg.port is None:
            emu = emu_mod.Emulator(fast=cfg.fast, bus_log=bus_log)
            for what, path, hint in (("firmware ELF", emu.elf, "make firmware"),
                                     ("emulator", emu.binary, "make native")):
                if not path.is_file():       # before the output folder exists
                    raise DemoError(f"{what} not found at {path} (build it: {hint})")
            out.mkdir(parents=True, exist_ok=True)
            port = emu.start()
            log(f"demo: emulated robot on {port} ({'fast' if cfg.fast else 'real time'})")
        else:
            port = cfg.port
        try:
            link = Link.open(port, cfg.baud)
        except LinkError as exc:
            raise DemoError(str(exc)) from None
        try:
            out.mkdir(parents=True, exist_ok=True)
            (out / "script.txt").write_text(script)
            ident = link.identity
            if ident and not ident.matches_robot(rb.sha256):
                log(f"demo: warning: firmware built from robot description {ident.robot_sha8}, "
                    f"shared/robot.toml is {rb.sha256[:8]} (rebuild and flash)")
            log(f"demo: streaming {len(stream.parse_script(script))} steps: "
                f"{params.cycles} {params.gait} cycles of {params.period_s:g} s")
            res, errors, t0 = _stream(link, script, events, params)
        except LinkError as exc:
            raise DemoError(f"robot link: {exc}") from None
        except KeyboardInterrupt:
            try:
                link.halt(0.5)          # a real robot must not walk on without us
            except LinkError:
                pass
            raise
        finally:
            link.close()
    except emu_mod.EmulatorError as exc:
        raise DemoError(str(exc)) from None
    finally:
        if emu is not None:
            emu_stats = emu.stop()

    write_phases(out / "phases.csv", events, t0)
    files = write_model(rb, model, params, out)
    frames = count_sync_writes(bus_log) if emu is not None and bus_log.is_file() else None
    names = [leg.name for leg in rb.legs]
    result = DemoResult(
        out_dir=str(out), target="emulator" if emu is not None else str(cfg.port),
        firmware=f"{ident.firmware} {ident.version}" if ident else "?",
        walk=params.as_dict(), commands_sent=res.sent, commands_ok=res.acked, errors=errors,
        control_frames=frames,
        emulated_s=emu_stats["t_us"] / 1e6 if emu_stats and "t_us" in emu_stats else None,
        phase_events=len(events),
        phase_period_s=measured_phase_period_s(events, len(rb.legs)),
        model_phase_period_s=model_phase_period_s(model),
        peak_force_N=dict(zip(names, peak_normal_N(model.constrained_N))),
        peak_force_min_norm_N=dict(zip(names, peak_normal_N(model.min_norm_N))),
        min_margin_mm=float(np.nanmin(model.margin_m)) * 1000.0,
        elapsed_s=time.monotonic() - t_start,
        files=sorted(str(p.relative_to(out)) for p in [out / "script.txt", out / "phases.csv", *files]
                     + ([bus_log] if emu is not None and bus_log.is_file() else [])),
    )
    (out / "summary.json").write_text(json.dumps(asdict(result), indent=2) + "\n")
    result.files.append("summary.json")
    return result


def format_summary(r: DemoResult) -> str:
    w = r.walk
    lines = [
        f"hexapod demo on the {r.target} ({r.firmware}): {w['cycles']} {w['gait']} cycles, "
        f"step {w['length_mm']:g} mm, height {w['height_mm']:g} mm, period {w['period_s']:g} s",
        f"  commands sent {r.commands_sent}, acknowledged {r.commands_ok}, errors {len(r.errors)}",
    ]
    lines += [f"    error: {e}" for e in r.errors]
    frames = ("not measured on a real board" if r.control_frames is None else
              f"{r.control_frames}" + (f" in {r.emulated_s:.1f} s emulated" if r.emulated_s else ""))
    lines.append(f"  control frames (SYNC_WRITE to the servos): {frames}")
    period = "n/a" if r.phase_period_s is None else f"{r.phase_period_s:.3f} s"
    lines.append(f"  phase events recorded {r.phase_events}, time between lift-offs "
                 f"{period} (model {r.model_phase_period_s:.3f} s)")
    lines.append("  peak foot force per leg [N] (friction-cone QP / eq 20 min-norm):")
    lines.append("    " + "  ".join(f"{k} {v:.2f}/{r.peak_force_min_norm_N[k]:.2f}"
                                    for k, v in r.peak_force_N.items()))
    lines.append(f"  minimum stability margin {r.min_margin_mm:.1f} mm")
    lines.append(f"  files in {r.out_dir}/: {', '.join(r.files)}")
    lines.append(f"  done in {r.elapsed_s:.1f} s")
    return "\n".join(lines)
