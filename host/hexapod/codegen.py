"""Generate the firmware's C header from the robot description.

Usage: ``python -m hexapod.codegen [--robot shared/robot.toml] OUT.h``

Every scalar of every table becomes ``ROBOT_<TABLE>_<KEY>``; each leg gets
``ROBOT_LEG<n>_<KEY>`` (n = 1..6) and one X-macro row in ``ROBOT_LEGS(X)``.
Values are written as C literals (floats as double constants): firmware code
turns them into fixed point with constant expressions, which the compiler
folds, so no float code reaches the AVR. Standard library only.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from . import robot as robot_mod


def _lit(v) -> str:
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        r = repr(v)
        return r if ("." in r or "e" in r) else r + ".0"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    raise TypeError(f"no C literal for {v!r}")


def render(rb: robot_mod.Robot) -> str:
    out: list[str] = []
    w = out.append
    w("/* Generated from %s by hexapod.codegen. Do not edit: edit the TOML. */" % rb.path.name)
    w("#ifndef ROBOT_CONFIG_H")
    w("#define ROBOT_CONFIG_H")
    w("")
    w('#define ROBOT_DESC_SHA256 "%s"' % rb.sha256)
    w('#define ROBOT_DESC_SHA8 "%s"' % rb.sha256[:8])
    w("#define ROBOT_NUM_LEGS %d" % len(rb.legs))
    w("#define ROBOT_NUM_SERVOS %d" % (3 * len(rb.legs)))
    w("#define ROBOT_SERVO_DEG_PER_TICK %s" % _lit(rb.deg_per_tick))
    w("")
    for table, body in rb.raw.items():
        if not isinstance(body, dict):
            continue
        w("/* [%s] */" % table)
        for key, val in body.items():
            if isinstance(val, (int, float, str, bool)):
                w("#define ROBOT_%s_%s %s" % (table.upper(), key.upper(), _lit(val)))
        w("")
    w("/* [[leg]] tables, leg number n = 1..6 */")
    for leg in rb.legs:
        n = leg.number
        yaw = math.radians(leg.mount_yaw_deg)
        w('#define ROBOT_LEG%d_NAME "%s"' % (n, leg.name))
        w("#define ROBOT_LEG%d_MOUNT_X_MM %s" % (n, _lit(leg.mount_x_mm)))
        w("#define ROBOT_LEG%d_MOUNT_Y_MM %s" % (n, _lit(leg.mount_y_mm)))
        w("#define ROBOT_LEG%d_MOUNT_YAW_DEG %s" % (n, _lit(leg.mount_yaw_deg)))
        w("#define ROBOT_LEG%d_MOUNT_COS %s" % (n, _lit(math.cos(yaw))))
        w("#define ROBOT_LEG%d_MOUNT_SIN %s" % (n, _lit(math.sin(yaw))))
        for j, jn in enumerate(robot_mod.JOINTS):
            w("#define ROBOT_LEG%d_%s_ID %d" % (n, jn.upper(), leg.ids[j]))
            w("#define ROBOT_LEG%d_%s_DIR %d" % (n, jn.upper(), leg.dirs[j]))
            w("#define ROBOT_LEG%d_%s_TRIM_TICKS %d" % (n, jn.upper(), leg.trim_ticks[j]))
    w("")
    w("/* X(index, name, mount_x_mm, mount_y_mm, mount_yaw_deg, cos, sin,")
    w(" *   coxa_id, femur_id, tibia_id, coxa_dir, femur_dir, tibia_dir,")
    w(" *   coxa_trim, femur_trim, tibia_trim) */")
    w("#define ROBOT_LEGS(X) \\")
    rows = []
    for leg in rb.legs:
        n = leg.number
        rows.append(
            "  X(%d, ROBOT_LEG%d_NAME, ROBOT_LEG%d_MOUNT_X_MM, ROBOT_LEG%d_MOUNT_Y_MM, "
            "ROBOT_LEG%d_MOUNT_YAW_DEG, ROBOT_LEG%d_MOUNT_COS, ROBOT_LEG%d_MOUNT_SIN, "
            "%d, %d, %d, %d, %d, %d, %d, %d, %d)"
            % ((leg.index,) + (n,) * 6 + leg.ids + leg.dirs + leg.trim_ticks)
        )
    w(" \\\n".join(rows))
    w("")
    w("#endif /* ROBOT_CONFIG_H */")
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hexapod.codegen", description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default=None, help="robot description (default: shared/robot.toml)")
    ap.add_argument("out", help="header to write")
    a = ap.parse_args(argv)
    try:
        rb = robot_mod.load(a.robot)
    except (OSError, robot_mod.DescriptionError, ValueError) as e:
        print(f"codegen: {e}", file=sys.stderr)
        return 2
    text = render(rb)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    # Only touch the file when it changes, so make/cmake do not rebuild needlessly.
    if not out.exists() or out.read_text() != text:
        out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
