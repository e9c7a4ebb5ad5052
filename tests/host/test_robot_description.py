"""The robot description is read by both sides and drives the firmware build."""

import subprocess
import sys
from pathlib import Path

import pytest

from hexapod import codegen, robot
from hexapod.paths import repo_root


def test_loads_paper_geometry():
    rb = robot.load()
    assert rb.link_lengths_mm == (52.0, 82.0, 140.0)
    assert [l.name for l in rb.legs] == ["LF", "LM", "LR", "RR", "RM", "RF"]
    assert sorted(rb.servo_ids) == list(range(1, 19))


def test_codegen_follows_a_changed_link_length(tmp_path):
    src = (repo_root() / "shared" / "robot.toml").read_text()
    changed = tmp_path / "robot.toml"
    changed.write_text(src.replace("femur_mm = 82.0", "femur_mm = 66.0"))
    out = tmp_path / "robot_config.h"
    assert codegen.main(["--robot", str(changed), str(out)]) == 0
    text = out.read_text()
    assert "#define ROBOT_GEOMETRY_FEMUR_MM 66.0" in text
    assert robot.load(changed).link_lengths_mm[1] == 66.0


def test_changed_description_reaches_the_compiled_firmware(tmp_path):
    """Compile a probe against a header made from an edited description."""
    src = (repo_root() / "shared" / "robot.toml").read_text()
    changed = tmp_path / "robot.toml"
    changed.write_text(src.replace("tibia_mm = 140.0", "tibia_mm = 133.0"))
    hdr = tmp_path / "robot_config.h"
    assert codegen.main(["--robot", str(changed), str(hdr)]) == 0
    probe = tmp_path / "probe.c"
    probe.write_text('#include <stdio.h>\n#include "robot_config.h"\n'
                     'int main(void){printf("%d\\n",(int)ROBOT_GEOMETRY_TIBIA_MM);return 0;}\n')
    exe = tmp_path / "probe"
    subprocess.run(["cc", "-I", str(tmp_path), str(probe), "-o", str(exe)], check=True)
    assert subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.strip() == "133"


@pytest.mark.parametrize("edit, message", [
    ("ids = [1, 3, 5]", "not unique"),
    ("coxa_mm = 52.0", "must be in"),
])
def test_bad_description_is_refused(tmp_path, edit, message):
    src = (repo_root() / "shared" / "robot.toml").read_text()
    bad = {"ids = [1, 3, 5]": src.replace("ids = [13, 15, 17]", "ids = [1, 15, 17]"),
           "coxa_mm = 52.0": src.replace("coxa_mm = 52.0", "coxa_mm = -1.0")}[edit]
    p = tmp_path / "robot.toml"
    p.write_text(bad)
    with pytest.raises(robot.DescriptionError, match=message):
        robot.load(p)


def test_cli_robot_json():
    out = subprocess.run([sys.executable, "-m", "hexapod.cli", "robot", "--json"],
                         capture_output=True, text=True, check=True).stdout
    assert '"link_lengths_mm"' in out
