"""Every command of docs/guide.md, run against the emulated robot.

The guide's ```firmware blocks are typed into the emulated robot (the real
firmware ELF in simavr) and each final line must agree with the one the guide
shows: same status (`ok` or the same error code), the same keys, and the same
values where the answer is deterministic (`fk`, `ik`, the firmware identity).
The ```console blocks are run one after the other in a temporary folder (the
`make` and `pio` ones in the repository), with the emulator's pseudo-terminal
in place of /dev/ttyUSB0 and a simulated DAQ (hexapod.daqsim) in place of
/dev/ttyUSB1; each must exit 0. Only the commands in HARDWARE_ONLY are skipped,
and the guide must mark exactly those.
"""

from __future__ import annotations

import os
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hexapod import daqsim, paths
from hexapod import emulator as emu_mod

ROOT = paths.repo_root()
GUIDE = ROOT / "docs" / "guide.md"
ROBOT_PORT, DAQ_PORT = "/dev/ttyUSB0", "/dev/ttyUSB1"
MARKERS = ("# needs the board", "# needs network")

#: The guide's commands that cannot run here, and why.
HARDWARE_ONLY = {
    "avrdude -c arduino -p atmega644p -b 38400 -P /dev/ttyUSB0 -U flash:w:build/avr/hexapod.hex:i":
        "writes the flash of a real board through its bootloader",
    "pio run -e arbotix -t upload --upload-port /dev/ttyUSB0":
        "flashes a real board (and downloads the atmelavr platform)",
    "pio test -e native":
        "downloads PlatformIO's native platform and GoogleTest",
    "avrdude -c usbasp -p atmega644p -U lfuse:r:-:h -U hfuse:r:-:h -U efuse:r:-:h":
        "reads the fuses through an ISP programmer",
}
#: Commands that run until Ctrl-C: what they must print first.
UNTIL_INTERRUPTED = {"hexapod emulate": re.compile(r"/dev/pts/\d+"),
                     "hexapod daqsim": re.compile(r"/dev/pts/\d+")}
#: Interactive commands: what the test types into them.
TYPED_INPUT = {f"hexapod monitor --port {ROBOT_PORT}": "version\n"}
#: Settled states: a person types the next motion command once the robot is in one.
SETTLED = ("relaxed", "standing", "walking", "sitting", "halted", "fault")
#: Reply keys whose value the guide shows exactly, and the tolerance for numbers.
EXACT = {"fk": 0.35, "ik": 0.06, "version": None}
EXACT_VERSION_KEYS = ("fw", "protocol")


# ---- reading the guide ------------------------------------------------------
def fenced_blocks(text: str) -> list[tuple[str, list[str]]]:
    return [(m.group(1), m.group(2).splitlines())
            for m in re.finditer(r"^```(\w*)\n(.*?)^```$", text, re.S | re.M)]


def console_commands() -> list[tuple[str, bool]]:
    """(command, marked as needing hardware) for every `$ ` line."""
    out = []
    for info, lines in fenced_blocks(GUIDE.read_text()):
        if info != "console":
            continue
        for line in lines:
            if line.startswith("$ "):
                cmd = line[2:].strip()
                marked = cmd.endswith(MARKERS)
                for m in MARKERS:
                    cmd = cmd.removesuffix(m).strip()
                out.append((cmd, marked))
    return out


def firmware_exchanges() -> list[tuple[str, str]]:
    """(typed line, final line the guide shows) for every `> ` line."""
    out = []
    for info, lines in fenced_blocks(GUIDE.read_text()):
        if info != "firmware":
            continue
        typed = None
        for line in lines:
            if line.startswith("> "):
                assert typed is None, f"guide: '{typed}' shows no final line"
                typed = line[2:]
            elif typed is not None and (line == "ok" or line.startswith(("ok ", "error "))):
                out.append((typed, line))
                typed = None
        assert typed is None, f"guide: '{typed}' shows no final line"
    return out


def _status(line: str) -> str:
    return "ok" if line.startswith("ok") else line.split(":")[0]


def _kv(line: str) -> dict[str, str]:
    return dict(w.split("=", 1) for w in line.split()[1:] if "=" in w)


# ---- the guide itself -------------------------------------------------------
def test_guide_marks_exactly_the_commands_skipped_here():
    marked = {c for c, m in console_commands() if m}
    assert marked == set(HARDWARE_ONLY)


def test_guide_covers_the_whole_procedure():
    typed = {t.split()[0] for t, _ in firmware_exchanges()}
    assert {"scan", "ping", "servo", "stand", "walk", "stop", "version"} <= typed
    words = {" ".join(c.split()[:2]) for c, _ in console_commands()}
    assert {"hexapod capture", "hexapod compare", "hexapod simulate", "make firmware",
            "pio run", "hexapod stream"} <= words
    assert "docs/guide.md" in (ROOT / "README.md").read_text()


# ---- firmware commands ------------------------------------------------------
def _settle(link, timeout_s: float = 30.0) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if _kv(link.cmd("status").final).get("state") in SETTLED:
            return
        time.sleep(0.05)
    raise AssertionError("robot did not settle")


def test_firmware_commands_answer_as_the_guide_says(link):
    exchanges = firmware_exchanges()
    assert len(exchanges) >= 15
    for typed, shown in exchanges:
        _settle(link)
        got = link.cmd(typed, timeout_s=10.0).final
        assert _status(got) == _status(shown), f"'{typed}': guide shows {shown!r}, firmware {got!r}"
        if not shown.startswith("ok"):
            continue
        want, have = _kv(shown), _kv(got)
        assert set(want) <= set(have), f"'{typed}': keys {sorted(want)} not all in {got!r}"
        word = typed.split()[0]
        if word in EXACT:
            keys = EXACT_VERSION_KEYS if word == "version" else want
            for k in keys:
                if EXACT[word] is None:
                    assert have[k] == want[k], f"'{typed}': {k}={have[k]}, guide {want[k]}"
                else:
                    assert abs(float(have[k]) - float(want[k])) <= EXACT[word], \
                        f"'{typed}': {k}={have[k]}, guide {want[k]}"


# ---- shell commands ---------------------------------------------------------
def _run_until_interrupted(cmd: str, cwd: Path, env: dict, want: re.Pattern) -> None:
    p = subprocess.Popen(cmd, shell=True, cwd=cwd, env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, start_new_session=True)
    try:
        seen = ""
        end = time.monotonic() + 20
        fd = p.stdout.fileno()
        while time.monotonic() < end and not want.search(seen):
            if not select.select([fd], [], [], max(0.0, end - time.monotonic()))[0]:
                break
            chunk = os.read(fd, 4096).decode(errors="replace")
            if not chunk:
                break
            seen += chunk
        assert want.search(seen), f"'{cmd}' printed {seen!r}"
        os.killpg(p.pid, signal.SIGINT)
        p.wait(timeout=10)
        assert p.returncode in (0, 130, -signal.SIGINT), f"'{cmd}' exited {p.returncode}"
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def _check_same_numbers_as_firmware(cmd: str, stdout: str) -> None:
    """`hexapod fk/ik ...` prints the numbers the guide shows for the firmware's `fk/ik ...`."""
    words = cmd.split()
    if words[:1] != ["hexapod"] or len(words) < 2 or words[1] not in ("fk", "ik"):
        return
    shown = dict(firmware_exchanges()).get(" ".join(words[1:]))
    assert shown, f"guide shows no firmware '{' '.join(words[1:])}' to compare '{cmd}' with"
    printed = [float(x) for x in re.findall(r"-?\d+\.\d+", stdout)]
    for key, value in _kv(shown).items():
        assert any(abs(p - float(value)) <= 0.06 for p in printed), \
            f"'{cmd}' printed {stdout!r}, the firmware's {key}={value} is not in it"


@pytest.mark.slow
def test_console_commands_run(tmp_path):
    env = dict(os.environ, BUILD=str(paths.build_dir()), HEXAPOD_BUILD=str(paths.build_dir()),
               PLATFORMIO_CORE_DIR=str(tmp_path / "pio-core"),
               PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    work = tmp_path / "work"
    work.mkdir()
    ran, failed = [], []
    # Real time, as a robot walks: the DAQ and the phase events share the wall clock.
    with emu_mod.Emulator(fast=False) as emu, daqsim.DaqSim(rate_hz=500.0, channels=1) as daq:
        for cmd, _ in console_commands():
            if cmd in HARDWARE_ONLY:
                continue
            real = cmd.replace(ROBOT_PORT, emu.port).replace(DAQ_PORT, daq.path)
            cwd = ROOT if cmd.split()[0] in ("make", "pio") else work
            try:            # go on after a failure, so one run names every broken command
                if cmd in UNTIL_INTERRUPTED:
                    _run_until_interrupted(real, cwd, env, UNTIL_INTERRUPTED[cmd])
                else:
                    r = subprocess.run(real, shell=True, cwd=cwd, env=env, input=TYPED_INPUT.get(cmd, ""),
                                       capture_output=True, text=True, timeout=120)
                    assert r.returncode == 0, \
                        f"'{cmd}' exited {r.returncode}:\n{r.stdout[-1500:]}\n{r.stderr[-1500:]}"
                    if cmd in TYPED_INPUT:
                        assert "fw=hexapod-fw" in r.stdout, r.stdout
                    _check_same_numbers_as_firmware(cmd, r.stdout)
            except (AssertionError, subprocess.TimeoutExpired) as exc:
                failed.append(str(exc))
            ran.append(cmd)
    assert not failed, "\n\n".join(failed)
    assert len(ran) == len(console_commands()) - len(HARDWARE_ONLY)
