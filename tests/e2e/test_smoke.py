"""The emulation path: the real AVR ELF in simavr answers on USART0."""

from hexapod import robot


def test_version_answers_over_the_pty(emulator, link):
    r = link.cmd("version")
    assert r.ok
    kv = r.kv()
    assert kv["fw"] == "hexapod-fw"
    assert kv["protocol"] == "1"
    # The firmware was compiled from the same robot description the host reads.
    assert kv["robot"] == robot.load().sha256[:8]


def test_emulator_reports_time_and_stack(emulator, link):
    link.cmd("version")
    s = emulator.stats()
    assert s["t_us"] > 0
    assert 0 < s["stack_max"] < 4096
