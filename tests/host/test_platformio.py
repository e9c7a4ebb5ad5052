"""platformio.ini is valid and builds what the CMake build builds.

PlatformIO cannot download its platforms here, so these tests check what can
be checked offline: `pio project config` parses and lints the file, the envs
carry the board and upload facts, PlatformIO's own source filter selects the
same files CMake compiles (from compile_commands.json), every one of them
finds its headers with the include paths platformio.ini gives, the pre-script
generates the same robot_config.h as CMake, env:arbotix's files compile and
link within the board's budget with its flags (Debian's avr-gcc standing in),
and the native suite runs with pio_main.cpp's main().
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from hexapod import paths

ROOT = paths.repo_root()
PIO = Path(sys.executable).with_name("pio")
C_EXTS = ("c", "cpp", "cc", "S")

pytestmark = pytest.mark.skipif(not PIO.exists(), reason="platformio not installed (make setup)")


@pytest.fixture(scope="module")
def pio_env(tmp_path_factory):
    # Keep PlatformIO's state out of the user's home.
    return dict(os.environ, PLATFORMIO_CORE_DIR=str(tmp_path_factory.mktemp("pio-core")))


@pytest.fixture(scope="module")
def config(pio_env):
    out = subprocess.run([str(PIO), "project", "config", "--json-output"], cwd=ROOT,
                         env=pio_env, capture_output=True, text=True, check=True).stdout
    return {section: dict(items) for section, items in json.loads(out)}


def _cmake_sources(tree: str, targets: set[str]) -> set[str]:
    """Sources of the given CMake targets, relative to the repo, from compile_commands.json."""
    cc = paths.build_dir() / tree / "compile_commands.json"
    if not cc.is_file():
        pytest.skip(f"{cc} missing: run `make native firmware` first")
    found = set()
    for entry in json.loads(cc.read_text()):
        m = re.search(r"CMakeFiles/([^/]+)\.dir/", entry.get("output", "") or entry["command"])
        if m and m.group(1) in targets:
            found.add(os.path.relpath(entry["file"], ROOT))
    return found


def _pio_sources(src_filter) -> set[str]:
    from platformio import fs
    return {p for p in fs.match_src_files(str(ROOT), src_filter, C_EXTS)}


def test_lint_is_clean(pio_env):
    r = subprocess.run([str(PIO), "project", "config", "--lint"], cwd=ROOT, env=pio_env,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "free from linting errors" in r.stdout
    assert "Warning" not in r.stdout + r.stderr


def test_arbotix_env_is_the_bare_metal_board(config):
    env = config["env:arbotix"]
    assert env["platform"] == "atmelavr"
    assert env["board"] == "arbotix_m"
    assert "framework" not in env
    assert env["upload_protocol"] == "arduino"
    assert int(env["upload_speed"]) == 38400
    assert config["platformio"]["boards_dir"] == str(ROOT / "boards")


def test_native_env_runs_googletest_on_the_core(config):
    env = config["env:native"]
    assert env["platform"] == "native"
    assert env["test_framework"] == "googletest"
    assert env["test_build_src"] is True
    assert config["platformio"]["test_dir"] == str(ROOT / "tests" / "native")


def test_board_manifest_matches_the_cmake_budgets(config):
    board = json.loads((ROOT / "boards" / "arbotix_m.json").read_text())
    assert board["build"] == {"f_cpu": "16000000L", "mcu": "atmega644p"}
    assert board["frameworks"] == []
    up = board["upload"]
    assert (up["maximum_ram_size"], up["protocol"], up["speed"]) == (4096, "arduino", 38400)
    cmake = (ROOT / "firmware" / "CMakeLists.txt").read_text()
    flash_max = int(re.search(r"set\(FLASH_MAX_BYTES (\d+)", cmake).group(1))
    ram_max = int(re.search(r"set\(RAM_MAX_BYTES (\d+)", cmake).group(1))
    assert up["maximum_size"] == flash_max == 63488
    assert int(config["env:arbotix"]["custom_static_ram_max_bytes"]) == ram_max


def test_arbotix_builds_the_files_of_the_cmake_firmware(config):
    pio = _pio_sources(config["env:arbotix"]["build_src_filter"])
    assert pio == _cmake_sources("avr", {"hexapod.elf"})
    assert "firmware/avr/main.c" in pio


def test_native_builds_the_files_of_the_cmake_test_binary(config):
    pio = _pio_sources(config["env:native"]["build_src_filter"])
    assert pio == _cmake_sources("native", {"hexcore", "hexhal_native", "vax12"})
    assert not any(p.startswith("firmware/avr/") for p in pio)


def test_flat_test_dir_is_one_suite_with_the_cmake_tests(config):
    from platformio.project.config import ProjectConfig
    from platformio.test.helpers import list_test_names
    cfg = ProjectConfig(str(ROOT / "platformio.ini"))
    # No test_* sub-folders: PlatformIO treats tests/native as one application.
    assert list_test_names(cfg) == []
    # The root of test_dir is compiled (non-recursively): CMake's test_*.cpp plus main().
    root_sources = {p.name for p in (ROOT / "tests" / "native").iterdir()
                    if p.is_file() and p.suffix.lstrip(".") in C_EXTS}
    cmake_tests = {Path(p).name for p in _cmake_sources("native", {"native_tests"})}
    assert root_sources == cmake_tests | {"pio_main.cpp"}
    assert "pio_main.cpp" not in cmake_tests


def _load_codegen_script():
    spec = importlib.util.spec_from_file_location("pio_codegen", ROOT / "tools" / "pio_codegen.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_prescript_generates_the_cmake_header(tmp_path, config):
    mod = _load_codegen_script()
    out = Path(mod.generate(str(ROOT), config["env"]["custom_robot_toml"], str(tmp_path)))
    cmake_hdr = paths.build_dir() / "native" / "generated" / "robot_config.h"
    if not cmake_hdr.is_file():
        pytest.skip("native build missing: run `make native`")
    assert out.read_text() == cmake_hdr.read_text()
    assert mod.WARNINGS == re.search(r"set\(HEXAPOD_WARNINGS ([^)]*)\)",
                                     (ROOT / "CMakeLists.txt").read_text()).group(1).split()


def test_prescript_adds_the_firmware_size_flags_cmake_compiles_with():
    flags = _load_codegen_script().avr_size_flags(str(ROOT))
    assert "-flto" in flags and "-mcall-prologues" in flags
    cc = paths.build_dir() / "avr" / "compile_commands.json"
    if not cc.is_file():
        pytest.skip(f"{cc} missing: run `make firmware` first")
    firmware = [e["command"].split() for e in json.loads(cc.read_text())
                if "hexapod.elf.dir" in (e.get("output", "") or e["command"])]
    assert firmware and all(set(flags) <= set(cmd) for cmd in firmware)


def test_prescript_refuses_a_missing_description(tmp_path):
    mod = _load_codegen_script()
    with pytest.raises(SystemExit, match="robot description not found"):
        mod.generate(str(ROOT), "shared/no_such.toml", str(tmp_path))
    assert not (tmp_path / "robot_config.h").exists()


@pytest.mark.skipif(shutil.which("g++") is None, reason="no host C++ compiler")
def test_every_native_source_finds_its_headers(tmp_path, config):
    """Preprocess each source with exactly the include paths platformio.ini gives."""
    _load_codegen_script().generate(str(ROOT), config["env"]["custom_robot_toml"], str(tmp_path))
    incs = [f for f in config["env:native"]["build_flags"] if f.startswith("-I")]
    sources = sorted(_pio_sources(config["env:native"]["build_src_filter"]))
    sources += [str(p.relative_to(ROOT)) for p in (ROOT / "tests" / "native").glob("*.cpp")]
    for src in sources:
        cc = "g++" if src.endswith(".cpp") else "gcc"
        r = subprocess.run([cc, "-M", *incs, f"-I{tmp_path}", "-Itests/native",
                            '-DHEXAPOD_ROOT="x"', '-DHEXAPOD_ROBOT="x"', src],
                           cwd=ROOT, capture_output=True, text=True)
        assert r.returncode == 0, f"{src}: {r.stderr[-500:]}"


@pytest.mark.skipif(shutil.which("avr-gcc") is None, reason="no avr-gcc (make setup)")
def test_arbotix_env_links_a_firmware_within_the_board_budget(tmp_path, config):
    """Compile and link env:arbotix's files the way its settings say, offline.

    PlatformIO would use its own avr-gcc; Debian's stands in for it here, with
    the board manifest's MCU and clock, the bare-metal C flags of the atmelavr
    platform, the env's build_flags and the pre-script's warnings.
    """
    mod = _load_codegen_script()
    mod.generate(str(ROOT), config["env"]["custom_robot_toml"], str(tmp_path))
    board = json.loads((ROOT / "boards" / "arbotix_m.json").read_text())
    env = config["env:arbotix"]
    mcu, f_cpu = board["build"]["mcu"], board["build"]["f_cpu"]
    flags = [f"-mmcu={mcu}", f"-DF_CPU={f_cpu}", "-Os", "-std=gnu11", "-ffunction-sections",
             "-fdata-sections", *env["build_flags"], f"-I{tmp_path}"]
    objs = []
    for src in sorted(_pio_sources(env["build_src_filter"])):
        obj = tmp_path / (src.replace("/", "_") + ".o")
        r = subprocess.run(["avr-gcc", *flags, *mod.WARNINGS, "-c", src, "-o", str(obj)],
                           cwd=ROOT, capture_output=True, text=True)
        assert r.returncode == 0, f"{src}: {r.stderr[-800:]}"
        objs.append(str(obj))
    elf = tmp_path / "firmware.elf"
    subprocess.run(["avr-gcc", f"-mmcu={mcu}", "-Os", "-Wl,--gc-sections", *objs, "-o", str(elf), "-lm"],
                   check=True, capture_output=True)
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "avr_size_check.py"), str(elf),
                        "--flash-max", str(board["upload"]["maximum_size"]),
                        "--ram-max", env["custom_static_ram_max_bytes"]], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.skipif(shutil.which("g++") is None, reason="no host C++ compiler")
def test_pio_main_runs_the_whole_native_suite(tmp_path):
    """PlatformIO links tests/native's root files into one program with pio_main.cpp.

    Linked here from CMake's objects of the same files and libraries, but with
    pio_main.cpp's main() instead of gtest_main: every test must still run.
    """
    cc = paths.build_dir() / "native" / "compile_commands.json"
    exe = paths.build_dir() / "native" / "tests" / "native" / "native_tests"
    if not (cc.is_file() and exe.is_file()):
        pytest.skip("native build missing: run `make native`")
    objs = []
    for e in json.loads(cc.read_text()):
        m = re.search(r"-o (CMakeFiles/native_tests\.dir/\S+\.o)", e["command"])
        if m:
            objs.append(str(Path(e["directory"]) / m.group(1)))
    libs = [paths.build_dir() / "native" / p for p in
            ("firmware/libhexhal_native.a", "emulator/libvax12.a", "firmware/libhexcore.a")]
    prog = tmp_path / "pio_native_tests"
    subprocess.run(["g++", "-std=gnu++17", str(ROOT / "tests" / "native" / "pio_main.cpp"), *objs,
                    "-Wl,--start-group", *[str(p) for p in libs if p.is_file()], "-Wl,--end-group",
                    "-lgtest", "-lpthread", "-lm", "-o", str(prog)],
                   check=True, capture_output=True)
    listed = subprocess.run([str(exe), "--gtest_list_tests"], capture_output=True, text=True, check=True).stdout
    n_tests = sum(1 for line in listed.splitlines() if line.startswith("  "))
    r = subprocess.run([str(prog), "--gtest_brief=1"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-2000:]
    assert f"[  PASSED  ] {n_tests} tests." in r.stdout
