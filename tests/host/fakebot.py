"""A scripted stand-in for the firmware on a pseudo-terminal (tests only).

It follows shared/protocol.md: one final line per command, information lines
with two leading spaces, ``#`` events at any time (also between a command's
information lines and its final line), ``!`` and ``?`` acted on mid-line.
"""

from __future__ import annotations

import os
import threading
import time
import tty


class FakeRobot:
    def __init__(self, *, version_line="ok fw=hexapod-fw version=0.1.0 protocol=1 robot=00000000",
                 silent=False, time_scale=0.05, stand_delay_s=0.1, boot_banner=None):
        self.version_line = version_line
        self.silent = silent
        self.time_scale = time_scale          # real seconds per firmware second
        self.stand_delay_s = stand_delay_s
        self.received: list[str] = []
        self.halts = 0
        self.state = "relaxed"
        self.gait = "tripod"
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        self.path = os.ttyname(self._slave)
        self._stop = threading.Event()
        self._walk_stop = threading.Event()
        self._wlock = threading.Lock()
        self._t0 = time.monotonic()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        if boot_banner:
            self.send(boot_banner)

    # --- output ------------------------------------------------------------
    def send(self, line: str) -> None:
        with self._wlock:
            try:
                os.write(self._master, line.encode() + b"\r\n")
            except OSError:
                pass

    def t_ms(self) -> int:
        return int((time.monotonic() - self._t0) * 1000 / self.time_scale)

    # --- input -------------------------------------------------------------
    def _run(self) -> None:
        buf = ""
        while not self._stop.is_set():
            try:
                data = os.read(self._master, 256).decode("ascii", "replace")
            except OSError:
                return
            for ch in data:
                if ch == "!":
                    buf = ""
                    self._halt()
                elif ch == "?":
                    if not self.silent:
                        self.send(f"# status {self._status()}")
                elif ch in "\r\n":
                    line, buf = buf.strip(), ""
                    if line:
                        self.received.append(line)
                        if not self.silent:
                            self._handle(line)
                else:
                    buf += ch

    def _status(self) -> str:
        return f"state={self.state} gait={self.gait} frame_hz=50 step=0 t_ms={self.t_ms()} vbat=11.8 faults=0"

    def _halt(self) -> None:
        self.halts += 1
        self._walk_stop.set()
        self.state = "halted"
        self.send("# halt")

    def _handle(self, line: str) -> None:
        w = line.split()
        cmd, args = w[0], w[1:]
        if cmd == "version":
            self.send(self.version_line)
        elif cmd == "status":
            self.send(f"ok {self._status()}")
        elif cmd == "help":
            self.send("  help  lists commands")
            self.send("# phase step=0 support=135 t_ms=0")
            self.send("  walk <length_mm> <height_mm> <period_s> [cycles]")
            self.send("ok")
        elif cmd == "stand":
            self.state = "moving"
            self.send("ok")
            threading.Timer(self.stand_delay_s, self._settle).start()
        elif cmd == "gait" and args and args[0] in ("tripod", "ripple", "wave"):
            self.gait = args[0]
            self.send(f"ok gait={self.gait}")
        elif cmd == "walk":
            if self.state == "halted":
                self.send("error 12: halted: send stand or relax first")
            elif len(args) < 3:
                self.send("error 2: walk needs length height period")
            elif float(args[0]) > 200:
                self.send("error 5: target out of reach")
            else:
                cycles = int(args[3]) if len(args) > 3 else 0
                self.state = "walking"
                self._walk_stop.clear()
                threading.Thread(target=self._walk, args=(float(args[2]), cycles), daemon=True).start()
                self.send("ok")
        elif cmd == "stop":
            self._walk_stop.set()
            self.send("ok")
        elif cmd == "sleepy":                 # answers late: tests the reply timeout
            threading.Timer(0.5, self.send, args=("ok late",)).start()
        else:
            self.send("error 1: unknown command")

    def _settle(self) -> None:
        if self.state == "moving":
            self.state = "standing"

    def _walk(self, period_s: float, cycles: int) -> None:
        # As the firmware's tripod: steps from 1, half a period each; N cycles
        # then the stop (ramp down over a cycle, steps into the stance) make
        # 2N + 3 steps (shared/protocol.md, Walks).
        step = 0
        half = period_s / 2 * self.time_scale
        while not self._walk_stop.is_set() and (cycles == 0 or step < 2 * cycles + 3):
            step += 1
            self.send(f"# phase step={step} support={'246' if step % 2 else '135'} t_ms={self.t_ms()}")
            if self._walk_stop.wait(half):
                break
        if self.state != "halted":
            self.state = "standing"
            self.send("# stopped")

    def close(self) -> None:
        self._stop.set()
        self._walk_stop.set()
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass
