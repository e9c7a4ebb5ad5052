"""PlatformIO post-script (env:arbotix): the CMake build's budget check.

After linking, tools/avr_size_check.py fails the build when flash exceeds the
board's upload.maximum_size (boards/arbotix_m.json: 63,488 bytes, what the
2 KB bootloader leaves) or static RAM exceeds custom_static_ram_max_bytes.
"""

Import("env")  # noqa: F821  (SCons builtin; PlatformIO runs this file)

_flash_max = int(env.BoardConfig().get("upload.maximum_size"))  # noqa: F821
_ram_max = int(env.GetProjectOption("custom_static_ram_max_bytes"))  # noqa: F821

env.AddPostAction(  # noqa: F821
    "$BUILD_DIR/${PROGNAME}.elf",
    env.VerboseAction(  # noqa: F821
        f'"$PYTHONEXE" "$PROJECT_DIR/tools/avr_size_check.py" "$TARGET" '
        f"--flash-max {_flash_max} --ram-max {_ram_max}",
        "Checking flash and static RAM budgets"),
)
