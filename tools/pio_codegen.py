# PlatformIO pre-build script: generate robot_config.h from shared/robot.toml
# into .pio/generated/ (the same generator the CMake build runs).
import os
import subprocess
import sys

Import("env")  # noqa: F821  (provided by PlatformIO's SCons)

root = env.subst("$PROJECT_DIR")  # noqa: F821
out = os.path.join(root, ".pio", "generated", "robot_config.h")
subprocess.check_call(
    [sys.executable, "-m", "hexapod.codegen", out],
    env=dict(os.environ, PYTHONPATH=os.path.join(root, "host")),
)
