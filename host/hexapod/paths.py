"""Where the repository's build products are.

``$HEXAPOD_BUILD`` overrides the build folder (default ``<repo>/build``), which
holds ``avr/`` (firmware ELF) and ``native/`` (core library, emulator).
"""

from __future__ import annotations

import os
from pathlib import Path


def repo_root() -> Path:
    """The repository checkout this package is installed from."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "shared" / "robot.toml").is_file() and (parent / "firmware").is_dir():
            return parent
    raise FileNotFoundError("not inside a hexapod checkout")


def build_dir() -> Path:
    env = os.environ.get("HEXAPOD_BUILD")
    return Path(env) if env else repo_root() / "build"


def firmware_elf() -> Path:
    return build_dir() / "avr" / "hexapod.elf"


def native_dir() -> Path:
    return build_dir() / "native"


def core_library() -> Path:
    """Shared library of the portable firmware core (for ctypes)."""
    return native_dir() / "firmware" / "libhexcore.so"
