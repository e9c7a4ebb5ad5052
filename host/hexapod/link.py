"""The robot link: the line protocol of ``shared/protocol.md`` over pyserial.

A background thread reads the port and sorts every line: ``#`` lines are
events (time-stamped on the host clock and handed to subscribers), lines
starting with two spaces are information lines of the command in flight, and
``ok ...`` / ``error <code>: <message>`` end it. Replies come back in command
order, so up to ``window`` commands may be in flight (default one).

    with Link.open("/dev/ttyUSB0") as link:      # checks firmware and protocol
        reply = link.command("stand")
        link.halt()

Every failure is a :class:`LinkError` subclass with a message a person can act on.
"""

from __future__ import annotations

import collections
import errno
import re
import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import serial

#: What ``version`` must report (shared/protocol.md).
FIRMWARE_NAME = "hexapod-fw"
PROTOCOL_VERSION = 1
#: Longest command line the firmware accepts (characters before the terminator).
MAX_LINE_CHARS = 63
#: Characters the firmware acts on the moment they arrive (never part of a line).
REALTIME_CHARS = "!?"
DEFAULT_BAUD = 115200

#: The host clock every event and DAQ sample is stamped with.
clock: Callable[[], float] = time.monotonic


class LinkError(Exception):
    """The robot link failed; the message says what to do about it."""


class PortNotFound(LinkError):
    pass


class PortBusy(LinkError):
    pass


class PortPermission(LinkError):
    pass


class NoAnswer(LinkError):
    """The robot did not reply in time."""


class FirmwareMismatch(LinkError):
    """Something answered, but it is not the hexapod firmware."""


class ProtocolMismatch(LinkError):
    """Our firmware, but a protocol version this host does not speak."""


class LinkClosed(LinkError):
    """The port went away (unplugged, closed)."""


class CommandError(LinkError):
    """The firmware answered ``error <code>: <message>``."""

    def __init__(self, command: str, reply: "Reply"):
        super().__init__(f"'{command}' -> error {reply.code}: {reply.message}")
        self.command = command
        self.reply = reply


def _kv(words: list[str]) -> dict[str, str]:
    return dict(w.split("=", 1) for w in words if "=" in w)


@dataclass(frozen=True)
class Event:
    """An asynchronous ``#`` line."""

    host_t_s: float                    #: :data:`clock` when the line ended
    text: str                          #: the line without ``#`` and the space
    kind: str = ""                     #: first word: phase, halt, stopped, fault, boot, status
    fields: dict[str, str] = field(default_factory=dict)

    @classmethod
    def parse(cls, line: str, host_t_s: float) -> "Event":
        text = line[1:].strip()
        words = text.split()
        return cls(host_t_s, text, words[0] if words else "", _kv(words[1:]))


@dataclass(frozen=True)
class Reply:
    """The final line of a command and the information lines before it."""

    ok: bool
    line: str                          #: the final line as received
    code: int = 0                      #: error code (0 when ok)
    message: str = ""                  #: error message
    fields: dict[str, str] = field(default_factory=dict)
    info: tuple[str, ...] = ()         #: information lines, leading spaces removed
    rtt_s: float = 0.0                 #: command written -> final line

    @classmethod
    def parse(cls, line: str, info: tuple[str, ...] = (), rtt_s: float = 0.0) -> "Reply":
        if line == "ok" or line.startswith("ok "):
            return cls(True, line, fields=_kv(line.split()[1:]), info=info, rtt_s=rtt_s)
        m = re.match(r"error (\d+)\s*:?\s*(.*)$", line)
        code, msg = (int(m.group(1)), m.group(2)) if m else (-1, line)
        return cls(False, line, code=code, message=msg, info=info, rtt_s=rtt_s)


@dataclass(frozen=True)
class Identity:
    """What ``version`` reported."""

    firmware: str
    version: str
    protocol: int
    robot_sha8: str

    def matches_robot(self, sha256: str) -> bool:
        """True when the firmware was built from this robot description."""
        return sha256.startswith(self.robot_sha8)


def is_final(line: str) -> bool:
    return line == "ok" or line.startswith("ok ") or line.startswith("error ")


def check_command_line(line: str) -> str:
    """The command as it will be sent, or ValueError saying why it cannot be."""
    cmd = line.strip()
    if not cmd:
        raise ValueError("empty command (the firmware ignores empty lines and would not reply)")
    if len(cmd) > MAX_LINE_CHARS:
        raise ValueError(f"command is {len(cmd)} characters, the firmware takes at most {MAX_LINE_CHARS}")
    bad = [c for c in cmd if not (" " <= c <= "~") and c != "\t"]
    if bad:
        raise ValueError(f"command contains a non-printable character {bad[0]!r}")
    rt = [c for c in cmd if c in REALTIME_CHARS]
    if rt:
        raise ValueError(f"'{rt[0]}' is a realtime character, not part of a command "
                         "(use halt() for '!' and request_status() for '?')")
    return cmd


def format_number(x: float, decimals: int = 3) -> str:
    """A number the firmware parses: decimal, no exponent, trailing zeros cut."""
    s = f"{float(x):.{decimals}f}".rstrip("0").rstrip(".")
    return "0" if s in ("", "-0") else s


def map_open_error(port: str, exc: Exception) -> LinkError:
    """Turn pyserial's open failure into an error that says what to do."""
    code = getattr(exc, "errno", None)
    text = str(exc)
    if code == errno.ENOENT or "No such file" in text:
        return PortNotFound(f"serial port {port} does not exist (is the cable plugged in? "
                            "`hexapod ports` lists the ports)")
    if code in (errno.EACCES, errno.EPERM) or "Permission denied" in text:
        return PortPermission(f"no permission to open {port} (add yourself to the 'dialout' group: "
                              "sudo usermod -aG dialout $USER, then log in again)")
    if code in (errno.EBUSY, errno.EAGAIN, errno.EWOULDBLOCK) or "lock" in text.lower():
        return PortBusy(f"serial port {port} is busy: another program (a serial monitor, a "
                        "capture) has it open; close that first")
    return LinkError(f"cannot open {port}: {text}")


def open_serial(port: str, baud: int, *, timeout_s: float = 0.05) -> serial.Serial:
    """Open a port exclusively (a second user gets :class:`PortBusy`)."""
    try:
        return serial.Serial(port, baud, timeout=timeout_s, write_timeout=2.0, exclusive=True)
    except (serial.SerialException, OSError, ValueError) as exc:
        raise map_open_error(port, exc) from exc


class _Pending:
    __slots__ = ("command", "sent_t", "info", "reply", "done")

    def __init__(self, command: str):
        self.command = command
        self.sent_t = 0.0
        self.info: list[str] = []
        self.reply: Reply | None = None
        self.done = threading.Event()


class Link:
    """A connection to the hexapod firmware (see the module docstring)."""

    def __init__(self, ser, *, port: str = "", reply_timeout_s: float = 2.0):
        self.ser = ser
        self.port = port or getattr(ser, "port", "") or ""
        self.reply_timeout_s = reply_timeout_s
        self.identity: Identity | None = None
        #: The last events and stray lines (neither event nor reply), for display.
        self.events: collections.deque[Event] = collections.deque(maxlen=1000)
        self.stray: collections.deque[str] = collections.deque(maxlen=100)
        self._subscribers: list[Callable[[Event], None]] = []
        self._pending: collections.deque[_Pending] = collections.deque()
        self._lock = threading.Lock()          # pending queue and subscribers
        self._write_lock = threading.Lock()
        self._event_cv = threading.Condition()
        self._discard_finals = 0               # late replies of timed-out commands
        self._closed = False
        self._error: LinkError | None = None
        self._reader = threading.Thread(target=self._read_loop, name=f"link-reader {self.port}",
                                        daemon=True)
        self._reader.start()

    # --- opening ---------------------------------------------------------
    @classmethod
    def open(cls, port: str, baud: int = DEFAULT_BAUD, *, check: bool = True,
             connect_timeout_s: float = 5.0, reply_timeout_s: float = 2.0) -> "Link":
        """Open ``port``; with ``check``, refuse anything but our firmware and protocol."""
        link = cls(open_serial(port, baud), port=port, reply_timeout_s=reply_timeout_s)
        if check:
            try:
                link.identify(connect_timeout_s)
            except BaseException:
                link.close()
                raise
        return link

    def identify(self, timeout_s: float = 5.0) -> Identity:
        """Ask ``version`` (retrying while a board boots) and check what answers."""
        deadline = clock() + timeout_s
        refusals = 0                           # one 'error 1' may be a garbled first line
        while True:
            self._write(b"\n")                 # ends any half line left in the firmware
            try:
                reply = self.command("version", timeout_s=min(1.0, max(0.1, deadline - clock())))
            except NoAnswer:
                if clock() < deadline:
                    continue
                if self.stray:
                    raise FirmwareMismatch(
                        f"{self.port} answered {self.stray[-1]!r}, which is not the hexapod "
                        "firmware (wrong baud, wrong port, or another firmware)") from None
                raise NoAnswer(f"no answer from the robot on {self.port} within {timeout_s:g} s "
                               "(powered? right port and baud? firmware flashed?)") from None
            if reply.ok:
                break
            refusals += 1
            if clock() >= deadline or reply.code != 1 or refusals > 1:
                raise FirmwareMismatch(f"{self.port} answered 'version' with {reply.line!r}: "
                                       "not the hexapod firmware")
        f = reply.fields
        if f.get("fw") != FIRMWARE_NAME:
            raise FirmwareMismatch(f"{self.port} runs {f.get('fw', reply.line)!r}, not {FIRMWARE_NAME}")
        try:
            proto = int(f.get("protocol", ""))
        except ValueError:
            raise FirmwareMismatch(f"{self.port}: version reply {reply.line!r} has no protocol number") \
                from None
        if proto != PROTOCOL_VERSION:
            raise ProtocolMismatch(f"firmware on {self.port} speaks protocol {proto}, this host "
                                   f"speaks {PROTOCOL_VERSION}: update the firmware or the host tool")
        self.identity = Identity(f["fw"], f.get("version", "?"), proto, f.get("robot", ""))
        return self.identity

    # --- commands --------------------------------------------------------
    def submit(self, line: str) -> _Pending:
        """Send one command without waiting; :meth:`wait` returns its reply."""
        cmd = check_command_line(line)
        self._raise_if_dead()
        p = _Pending(cmd)
        with self._lock:
            self._pending.append(p)
            p.sent_t = clock()
        try:
            self._write(cmd.encode("ascii") + b"\n")
        except LinkError:
            with self._lock:
                if p in self._pending:
                    self._pending.remove(p)
            raise
        return p

    def wait(self, p: _Pending, timeout_s: float | None = None) -> Reply:
        t = self.reply_timeout_s if timeout_s is None else timeout_s
        if not p.done.wait(t):
            with self._lock:
                if p.reply is None and p in self._pending:
                    # Keep later replies matched to their own commands.
                    self._pending.remove(p)
                    self._discard_finals += 1
            if p.reply is None:
                self._raise_if_dead()
                raise NoAnswer(f"no reply to '{p.command}' from {self.port} within {t:g} s")
        if p.reply is None:
            self._raise_if_dead()
            raise LinkClosed(f"{self.port} closed while waiting for '{p.command}'")
        return p.reply

    def command(self, line: str, *, timeout_s: float | None = None, check: bool = False) -> Reply:
        """Send one command and wait for its final line; ``check`` raises on ``error``."""
        p = self.submit(line)
        reply = self.wait(p, timeout_s)
        if check and not reply.ok:
            raise CommandError(p.command, reply)
        return reply

    def in_flight(self) -> int:
        with self._lock:
            return len(self._pending)

    def halt(self, wait_s: float = 1.0) -> Event | None:
        """Send ``!`` and wait for the ``# halt`` event (None if it did not come)."""
        since = clock()
        self._write(b"!")
        return self.wait_event("halt", wait_s, since_t_s=since)

    def request_status(self) -> None:
        """Send ``?``: the firmware answers with a ``# status`` event (a heartbeat)."""
        self._write(b"?")

    # --- events ----------------------------------------------------------
    def subscribe(self, callback: Callable[[Event], None]) -> Callable[[], None]:
        """Call ``callback(event)`` (from the reader thread) for every event; returns unsubscribe."""
        with self._lock:
            self._subscribers.append(callback)

        def unsubscribe() -> None:
            with self._lock:
                if callback in self._subscribers:
                    self._subscribers.remove(callback)
        return unsubscribe

    def wait_event(self, match: Callable[[Event], bool] | str, timeout_s: float,
                   *, since_t_s: float | None = None) -> Event | None:
        """The first event (already received after ``since_t_s``, or arriving) that matches."""
        pred = (lambda e: e.kind == match) if isinstance(match, str) else match
        since = clock() if since_t_s is None else since_t_s
        deadline = clock() + timeout_s
        with self._event_cv:
            while True:
                for e in self.events:
                    if e.host_t_s >= since and pred(e):
                        return e
                left = deadline - clock()
                if left <= 0 or self._closed:
                    return None
                self._event_cv.wait(min(left, 0.1))

    # --- plumbing --------------------------------------------------------
    def _raise_if_dead(self) -> None:
        if self._error is not None:
            raise self._error
        if self._closed:
            raise LinkClosed(f"link to {self.port} is closed")

    def _write(self, data: bytes) -> None:
        self._raise_if_dead()
        try:
            with self._write_lock:
                self.ser.write(data)
        except serial.SerialTimeoutException as exc:
            raise NoAnswer(f"{self.port} does not take data (flow control? unplugged?)") from exc
        except (serial.SerialException, OSError) as exc:
            raise LinkClosed(f"writing to {self.port} failed: {exc}") from exc

    def _read_loop(self) -> None:
        buf = b""
        while not self._closed:
            try:
                data = self.ser.read(max(1, self.ser.in_waiting))
            except (serial.SerialException, OSError, TypeError, AttributeError) as exc:
                if not self._closed:
                    self._error = LinkClosed(f"{self.port} went away: {exc}")
                break
            if not data:
                continue
            buf += data
            *lines, buf = re.split(rb"\r\n|\r|\n", buf)
            now = clock()
            for raw in lines:
                if raw:
                    self._dispatch(raw.decode("ascii", errors="replace"), now)
            if len(buf) > 4096:                # a device that never ends a line
                self.stray.append(buf[:80].decode("ascii", errors="replace"))
                buf = b""
        self._closed = True
        with self._lock:
            pending, self._pending = list(self._pending), collections.deque()
        for p in pending:
            p.done.set()
        with self._event_cv:
            self._event_cv.notify_all()

    def _dispatch(self, line: str, now: float) -> None:
        if line.startswith("#"):
            ev = Event.parse(line, now)
            with self._event_cv:
                self.events.append(ev)
                self._event_cv.notify_all()
            with self._lock:
                subs = list(self._subscribers)
            for cb in subs:
                cb(ev)
            return
        with self._lock:
            head = self._pending[0] if self._pending else None
            if is_final(line):
                if self._discard_finals:
                    self._discard_finals -= 1
                    return
                if head is None:
                    self.stray.append(line)
                    return
                self._pending.popleft()
                head.reply = Reply.parse(line, tuple(head.info), now - head.sent_t)
                head.done.set()
            elif line.startswith("  ") and head is not None:
                head.info.append(line[2:])
            else:
                self.stray.append(line)

    def close(self) -> None:
        self._closed = True
        if self._reader is not threading.current_thread():
            self._reader.join(timeout=1.0)
        try:
            self.ser.close()                   # pyserial makes a second close harmless
        except (serial.SerialException, OSError):
            pass

    def __enter__(self) -> "Link":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
