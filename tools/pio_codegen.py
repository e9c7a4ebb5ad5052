"""PlatformIO pre-script: what CMakeLists.txt does around the compiler.

- generates robot_config.h from the robot description (option
  ``custom_robot_toml``) with the same generator and arguments as the CMake
  build, into ``$BUILD_DIR/generated/`` (CMake: ``<build>/generated/``);
- compiles our own C files (firmware/, emulator/) with the project's strict
  warnings and C11, leaving libraries such as GoogleTest alone;
- gives the native tests HEXAPOD_ROOT and HEXAPOD_ROBOT, as CMake does;
- adds the firmware's size flags (cmake/avr_size_flags.txt) on atmelavr.

``generate()`` is plain Python so the tests can run it without SCons.
"""

import os
import subprocess
import sys

# Same list as HEXAPOD_WARNINGS in CMakeLists.txt.
WARNINGS = ["-Wall", "-Wextra", "-Wshadow", "-Wstrict-prototypes", "-Werror"]
OWN_DIRS = ("firmware", "emulator")


def generate(project_dir, robot_toml, out_dir):
    """Write out_dir/robot_config.h from robot_toml; return its path."""
    if sys.version_info < (3, 11):
        raise SystemExit("pio_codegen: Python 3.11 or newer is needed (tomllib); "
                         "install PlatformIO into the project's .venv: make setup")
    robot = os.path.join(project_dir, robot_toml)
    if not os.path.isfile(robot):
        raise SystemExit(f"pio_codegen: robot description not found: {robot}")
    out = os.path.join(out_dir, "robot_config.h")
    subprocess.check_call(
        [sys.executable, "-m", "hexapod.codegen", "--robot", robot, out],
        env=dict(os.environ, PYTHONPATH=os.path.join(project_dir, "host")),
    )
    return out


def _is_own(project_dir, path):
    rel = os.path.relpath(os.path.abspath(path), project_dir)
    return rel.split(os.sep)[0] in OWN_DIRS


def _configure(env):
    root = env.subst("$PROJECT_DIR")
    gen_dir = env.subst("$BUILD_DIR/generated")
    generate(root, env.GetProjectOption("custom_robot_toml"), gen_dir)
    env.Append(CPPPATH=[gen_dir])
    if env.subst("$PIOPLATFORM") == "native":
        env.Append(CFLAGS=["-std=gnu11"], CXXFLAGS=["-std=gnu++17"],
                   CPPDEFINES=[("HEXAPOD_ROOT", env.StringifyMacro(root)),
                               ("HEXAPOD_ROBOT", env.StringifyMacro(
                                   os.path.join(root, env.GetProjectOption("custom_robot_toml"))))])

    def strict(build_env, node):
        src = node.srcnode().get_abspath()
        if not (src.endswith(".c") and _is_own(root, src)):
            return node
        return build_env.Object(node, CCFLAGS=build_env["CCFLAGS"] + WARNINGS)

    env.AddBuildMiddleware(strict)
    if env.subst("$PIOPLATFORM") == "atmelavr":
        # The firmware ELF is compiled and linked with the same size flags as
        # in the CMake build; with LTO the code is generated at link time.
        flags = avr_size_flags(root)
        env.Append(CCFLAGS=flags, LINKFLAGS=flags + ["-Os", "-Wl,--relax"])


def avr_size_flags(project_dir):
    """The firmware's size flags, one per line in cmake/avr_size_flags.txt."""
    with open(os.path.join(project_dir, "cmake", "avr_size_flags.txt")) as f:
        return [line.strip() for line in f if line.strip()]


try:
    Import  # noqa: F821  (an SCons builtin when PlatformIO runs this file)
except NameError:  # imported by a test
    pass
else:
    Import("env")  # noqa: F821
    _configure(env)  # noqa: F821
