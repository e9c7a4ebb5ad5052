"""Command scripts streamed over a :class:`~hexapod.link.Link`, and the walk helper.

A script is firmware commands, one a line; ``#`` starts a comment, blank lines
are skipped and ``wait <seconds>`` pauses (sending the ``?`` heartbeat so a
firmware with ``link_timeout_ms`` keeps walking). The whole script is checked
before anything is sent, so a typo on line 40 moves nothing.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

from .link import (CommandError, Event, Link, LinkError, Reply, check_command_line, clock,
                   format_number)

#: Longest ``wait`` a script may ask for.
MAX_WAIT_S = 3600.0
#: Largest number of commands in flight (the firmware's receive buffer is small).
MAX_WINDOW = 8


class ScriptError(ValueError):
    """A script line that cannot be sent; ``lineno`` is 1-based."""

    def __init__(self, lineno: int, message: str):
        super().__init__(f"line {lineno}: {message}")
        self.lineno = lineno


@dataclass(frozen=True)
class Step:
    lineno: int
    command: str | None = None       #: a firmware command, or None for a wait
    wait_s: float = 0.0


def parse_script(text: str) -> list[Step]:
    """The steps of a script, or ScriptError for the first bad line."""
    steps = []
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        words = line.split()
        if words[0] == "wait":
            if len(words) != 2:
                raise ScriptError(n, "wait takes one number of seconds, e.g. 'wait 2.5'")
            try:
                s = float(words[1])
            except ValueError:
                raise ScriptError(n, f"wait: {words[1]!r} is not a number of seconds") from None
            if not (math.isfinite(s) and 0.0 <= s <= MAX_WAIT_S):
                raise ScriptError(n, f"wait {words[1]}: must be 0..{MAX_WAIT_S:g} s")
            steps.append(Step(n, None, s))
            continue
        try:
            steps.append(Step(n, check_command_line(line)))
        except ValueError as exc:
            raise ScriptError(n, str(exc)) from None
    return steps


@dataclass
class StreamResult:
    sent: int = 0                    #: commands written
    acked: int = 0                   #: commands answered ok
    error_lineno: int | None = None  #: script line of the first error reply
    error: Reply | None = None
    replies: list[tuple[Step, Reply]] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.error is None


def stream_script(link: Link, steps: list[Step], *, window: int = 1,
                  on_progress: Callable[[int, int, Step, Reply | None], None] | None = None,
                  on_event: Callable[[Event], None] | None = None,
                  heartbeat_s: float = 0.5, reply_timeout_s: float | None = None,
                  sleep: Callable[[float], None] = time.sleep) -> StreamResult:
    """Send ``steps`` in order, at most ``window`` unacknowledged, stop at the first error.

    With ``window`` > 1, commands already in flight when an error arrives are still
    answered (and recorded) but nothing after them is sent. ``on_progress(done,
    total, step, reply)`` follows every acknowledged command and every wait.
    """
    if not 1 <= window <= MAX_WINDOW:
        raise ValueError(f"window must be 1..{MAX_WINDOW}, got {window}")
    unsub = link.subscribe(on_event) if on_event else None
    res = StreamResult()
    inflight: list[tuple[Step, object]] = []
    total = len(steps)
    done = 0

    def collect_one() -> None:
        nonlocal done
        step, p = inflight.pop(0)
        reply = link.wait(p, reply_timeout_s)
        res.replies.append((step, reply))
        done += 1
        if reply.ok:
            res.acked += 1
        elif res.error is None:
            res.error, res.error_lineno = reply, step.lineno
        if on_progress:
            on_progress(done, total, step, reply)

    try:
        for step in steps:
            if res.error is not None:
                break
            if step.command is None:
                while inflight:
                    collect_one()
                if res.error is not None:
                    break
                _wait_with_heartbeat(link, step.wait_s, heartbeat_s, sleep)
                done += 1
                if on_progress:
                    on_progress(done, total, step, None)
                continue
            while len(inflight) >= window:
                collect_one()
            if res.error is not None:
                break
            inflight.append((step, link.submit(step.command)))
            res.sent += 1
        while inflight:
            collect_one()
    finally:
        if unsub:
            unsub()
    return res


def _wait_with_heartbeat(link: Link, wait_s: float, heartbeat_s: float,
                         sleep: Callable[[float], None]) -> None:
    end = clock() + wait_s
    while True:
        left = end - clock()
        if left <= 0:
            return
        if heartbeat_s > 0:
            link.request_status()
            sleep(min(left, heartbeat_s))
        else:
            sleep(left)


@dataclass(frozen=True)
class WalkParams:
    """Arguments of the firmware's ``walk`` command (defaults: robot.toml [gait])."""

    length_mm: float
    height_mm: float
    period_s: float
    cycles: int = 0
    heading_deg: float = 0.0
    turn_deg: float = 0.0
    gait: str = "tripod"

    @classmethod
    def from_robot(cls, rb, **overrides) -> "WalkParams":
        g = rb.raw["gait"]
        base = dict(length_mm=float(g["step_length_mm"]), height_mm=float(g["step_height_mm"]),
                    period_s=float(g["period_s"]))
        base.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**base)

    def command(self) -> str:
        if self.cycles < 0:
            raise ValueError("cycles must be >= 0 (0 walks until stop)")
        if not self.period_s > 0:
            raise ValueError("period must be > 0 s")
        if self.gait not in ("tripod", "ripple", "wave"):
            raise ValueError(f"gait must be tripod, ripple or wave, not {self.gait!r}")
        words = ["walk", format_number(self.length_mm, 1), format_number(self.height_mm, 1),
                 format_number(self.period_s, 3), str(int(self.cycles))]
        if self.heading_deg or self.turn_deg:
            words += [format_number(self.heading_deg, 1), format_number(self.turn_deg, 1)]
        return check_command_line(" ".join(words))

    def as_dict(self) -> dict:
        return dict(gait=self.gait, length_mm=self.length_mm, height_mm=self.height_mm,
                    period_s=self.period_s, cycles=self.cycles, heading_deg=self.heading_deg,
                    turn_deg=self.turn_deg)


def wait_state(link: Link, states: tuple[str, ...], timeout_s: float, poll_s: float = 0.1,
               sleep: Callable[[float], None] = time.sleep) -> str:
    """Poll ``status`` until the state is one of ``states``; returns it."""
    deadline = clock() + timeout_s
    while True:
        st = link.command("status", check=True).fields.get("state", "")
        if st in states:
            return st
        if clock() >= deadline:
            raise LinkError(f"robot still '{st}' after {timeout_s:g} s, expected {'/'.join(states)}")
        sleep(poll_s)


def walk(link: Link, params: WalkParams, *, stand: bool = True, wait: bool = True,
         on_event: Callable[[Event], None] | None = None, settle_s: float = 10.0) -> Event | None:
    """Stand, choose the gait, walk; with ``wait`` and cycles > 0, until ``# stopped``.

    Returns the ``# stopped`` event (or None when not waiting). Raises CommandError when
    the firmware refuses a step, LinkError when the walk does not end in time.
    """
    cmd = params.command()
    unsub = link.subscribe(on_event) if on_event else None
    try:
        if stand:
            link.command("stand", check=True)
            wait_state(link, ("standing",), settle_s)
        link.command(f"gait {params.gait}", check=True)
        started = clock()
        link.command(cmd, check=True)
        if not (wait and params.cycles > 0):
            return None
        # The stop after the last cycle ramps down over one more cycle and
        # then steps into the stance (shared/protocol.md, Walks): 1.5 cycles.
        budget = (params.cycles + 2) * params.period_s + settle_s
        ev = link.wait_event(lambda e: e.kind in ("stopped", "fault", "halt"), budget,
                             since_t_s=started)
        if ev is None:
            raise LinkError(f"walk did not end within {budget:g} s")
        if ev.kind != "stopped":
            raise LinkError(f"walk ended by '# {ev.text}'")
        return ev
    finally:
        if unsub:
            unsub()


__all__ = ["ScriptError", "Step", "parse_script", "StreamResult", "stream_script", "WalkParams",
           "walk", "wait_state", "CommandError"]
