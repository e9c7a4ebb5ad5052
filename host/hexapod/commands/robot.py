"""``hexapod robot``: show the robot description the tools use."""

from __future__ import annotations

import json

from .. import robot as robot_mod


def register(sub) -> None:
    p = sub.add_parser("robot", help="print the robot description (legs, servos, limits)")
    p.add_argument("--robot", default=None, help="robot description TOML (default shared/robot.toml)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args) -> int:
    rb = robot_mod.load(args.robot)
    if args.json:
        print(json.dumps({
            "path": str(rb.path),
            "sha256": rb.sha256,
            "link_lengths_mm": rb.link_lengths_mm,
            "total_mass_kg": rb.total_mass_kg,
            "legs": [
                {"number": l.number, "name": l.name, "mount_mm": [l.mount_x_mm, l.mount_y_mm],
                 "mount_yaw_deg": l.mount_yaw_deg, "ids": l.ids, "dirs": l.dirs, "trim_ticks": l.trim_ticks}
                for l in rb.legs
            ],
        }, indent=2))
        return 0
    c, f, t = rb.link_lengths_mm
    print(f"{rb.raw['robot']['name']}  ({rb.path}, sha256 {rb.sha256[:8]})")
    print(f"links coxa {c} mm, femur {f} mm, tibia {t} mm; total mass {rb.total_mass_kg:.3f} kg")
    for l in rb.legs:
        print(f"  leg {l.number} {l.name}: mount ({l.mount_x_mm:+.0f}, {l.mount_y_mm:+.0f}) mm "
              f"yaw {l.mount_yaw_deg:+.0f} deg, ids {l.ids}, dirs {l.dirs}, trim {l.trim_ticks}")
    return 0
