"""The robot description: load and check ``shared/robot.toml``.

This module uses only the standard library, so the firmware build can run it
(through :mod:`hexapod.codegen`) before any virtualenv exists.

Conventions (frames, leg numbers, angle signs) are written in the TOML file's
header comment; this module does not restate them.
"""

from __future__ import annotations

import hashlib
import math
import os
import tomllib
from dataclasses import dataclass
from pathlib import Path

#: Joint names in chain order.
JOINTS = ("coxa", "femur", "tibia")


def default_path() -> Path:
    """Path of the robot description: ``$HEXAPOD_ROBOT`` or the repository's."""
    env = os.environ.get("HEXAPOD_ROBOT")
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for parent in here.parents:
        cand = parent / "shared" / "robot.toml"
        if cand.is_file():
            return cand
    raise FileNotFoundError("shared/robot.toml not found; set HEXAPOD_ROBOT")


class DescriptionError(ValueError):
    """The robot description is missing a key or has an impossible value."""


@dataclass(frozen=True)
class Leg:
    """One leg: its mount on the body and its three servos."""

    index: int            #: 0-based index (leg number - 1)
    name: str             #: "LF", "LM", ...
    mount_x_mm: float
    mount_y_mm: float
    mount_yaw_deg: float
    ids: tuple[int, int, int]
    dirs: tuple[int, int, int]
    trim_ticks: tuple[int, int, int]

    @property
    def number(self) -> int:
        """The paper's 1-based leg number."""
        return self.index + 1


@dataclass(frozen=True)
class Robot:
    """Parsed robot description. ``raw`` keeps every table of the file."""

    raw: dict
    path: Path
    sha256: str
    legs: tuple[Leg, ...]

    # --- convenient views of the raw tables -------------------------------
    @property
    def geometry(self) -> dict:
        return self.raw["geometry"]

    @property
    def link_lengths_mm(self) -> tuple[float, float, float]:
        g = self.raw["geometry"]
        return (float(g["coxa_mm"]), float(g["femur_mm"]), float(g["tibia_mm"]))

    @property
    def deg_per_tick(self) -> float:
        s = self.raw["servo"]
        return float(s["range_deg"]) / float(s["ticks_per_rev_range"])

    def joint_limits_deg(self) -> tuple[tuple[float, float], ...]:
        """(min, max) in paper joint angles for coxa, femur, tibia."""
        j = self.raw["joints"]
        return tuple((float(j[f"{n}_min_deg"]), float(j[f"{n}_max_deg"])) for n in JOINTS)

    def angle_at_centre_deg(self) -> tuple[float, float, float]:
        j = self.raw["joints"]
        return tuple(float(j[f"{n}_angle_at_centre_deg"]) for n in JOINTS)  # type: ignore[return-value]

    @property
    def link_masses_kg(self) -> tuple[float, float, float]:
        m = self.raw["mass"]
        return tuple(float(m[f"{n}_kg"]) for n in JOINTS)  # type: ignore[return-value]

    @property
    def total_mass_kg(self) -> float:
        return float(self.raw["mass"]["body_kg"]) + len(self.legs) * sum(self.link_masses_kg)

    @property
    def servo_ids(self) -> list[int]:
        return [i for leg in self.legs for i in leg.ids]


def _require(table: dict, key: str, where: str):
    if key not in table:
        raise DescriptionError(f"{where}: missing key '{key}'")
    return table[key]


def _validate(raw: dict, legs: tuple[Leg, ...]) -> None:
    for section in ("geometry", "servo", "joints", "mass", "stance", "gait"):
        _require(raw, section, "robot.toml")
    g = raw["geometry"]
    for k in ("coxa_mm", "femur_mm", "tibia_mm"):
        v = float(_require(g, k, "[geometry]"))
        if not (0.0 < v < 1000.0):
            raise DescriptionError(f"[geometry] {k} = {v}: must be in (0, 1000) mm")
    if len(legs) != 6:
        raise DescriptionError(f"expected 6 [[leg]] tables, found {len(legs)}")
    ids = [i for leg in legs for i in leg.ids]
    if len(set(ids)) != len(ids):
        raise DescriptionError(f"servo IDs are not unique: {ids}")
    for i in ids:
        if not (0 <= i <= 253):
            raise DescriptionError(f"servo ID {i} outside 0..253")
    for leg in legs:
        if any(d not in (-1, 1) for d in leg.dirs):
            raise DescriptionError(f"leg {leg.name}: dirs must be +1 or -1")
    j = raw["joints"]
    for n in JOINTS:
        lo, hi = float(j[f"{n}_min_deg"]), float(j[f"{n}_max_deg"])
        if not lo < hi:
            raise DescriptionError(f"[joints] {n}: min {lo} must be below max {hi}")


def load(path: str | os.PathLike | None = None) -> Robot:
    """Read and check the robot description (default: :func:`default_path`)."""
    p = Path(path) if path is not None else default_path()
    data = p.read_bytes()
    raw = tomllib.loads(data.decode("utf-8"))
    legs = []
    for i, t in enumerate(raw.get("leg", [])):
        where = f"[[leg]] #{i + 1}"
        legs.append(
            Leg(
                index=i,
                name=str(_require(t, "name", where)),
                mount_x_mm=float(_require(t, "mount_x_mm", where)),
                mount_y_mm=float(_require(t, "mount_y_mm", where)),
                mount_yaw_deg=float(_require(t, "mount_yaw_deg", where)),
                ids=tuple(int(v) for v in _require(t, "ids", where)),  # type: ignore[arg-type]
                dirs=tuple(int(v) for v in _require(t, "dirs", where)),  # type: ignore[arg-type]
                trim_ticks=tuple(int(v) for v in _require(t, "trim_ticks", where)),  # type: ignore[arg-type]
            )
        )
    legs_t = tuple(legs)
    _validate(raw, legs_t)
    return Robot(raw=raw, path=p, sha256=hashlib.sha256(data).hexdigest(), legs=legs_t)


def mount_yaw_rad(leg: Leg) -> float:
    return math.radians(leg.mount_yaw_deg)
