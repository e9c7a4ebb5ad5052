"""`make fuzz` keeps building: its three libFuzzer targets link a hand-picked
set of firmware files (tests/fuzz/run.sh), which a change elsewhere can break
without any other test noticing. One second of fuzzing each, in a scratch
build folder."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.skipif(shutil.which("clang") is None, reason="clang (make setup installs it) not found")
def test_fuzz_targets_build_and_run(tmp_path):
    env = dict(os.environ, HEXAPOD_BUILD=str(tmp_path), FUZZ_SECONDS="1")
    r = subprocess.run(["bash", str(ROOT / "tests" / "fuzz" / "run.sh")], env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    for target in ("dxl_parser", "vax12", "dxl_txn"):
        assert f"fuzz {target}: stat::number_of_executed_units" in r.stdout, r.stdout
