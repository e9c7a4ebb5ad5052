"""Float64 reference kinematics (paper Table 1, eqs 2-4), vectorised with numpy.

Same conventions and numbers as the firmware (``shared/robot.toml``, header
comment): leg frame {0} of eq 2, joint angles in degrees, knee-up branch
``t3 >= 0``, ``R = Rz(yaw) Ry(pitch) Rx(roll)`` for the body pose in the world.
Every function takes arrays of points (last axis = x, y, z) and loops over
none of them.

IK (the exact inverse of eq 2, law of cosines)::

    t1 = atan2(y, x)          r = hypot(x, y) - coxa          d^2 = r^2 + z^2
    t3 = acos((d^2 - femur^2 - tibia^2) / (2 femur tibia))                (>= 0)
    t2 = atan2(z, r) + atan2(tibia sin t3, femur + tibia cos t3)

Targets are classified like the firmware's: ``OK``, ``OUT_OF_REACH`` (no
solution: farther than femur + tibia, beyond a slack of ``reach_tol_mm``, or
closer than |femur - tibia|) or ``JOINT_LIMIT`` (a joint outside [joints], or
a servo tick outside [servo] when ticks are asked for).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import robot as robot_mod

OK = 0
OUT_OF_REACH = 1
JOINT_LIMIT = 2
STATUS_NAMES = {OK: "ok", OUT_OF_REACH: "out_of_reach", JOINT_LIMIT: "joint_limit"}

#: Slack beyond the outer reach boundary that still counts as on it (fully
#: stretched). The firmware's KIN_REACH_TOL_Q6MM is 1/64 mm;
#: tests/host/test_kinematics_firmware.py checks that the two agree.
REACH_TOL_MM = 1.0 / 64.0


def rotation(roll_deg, pitch_deg, yaw_deg) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll); broadcasts, result shape (..., 3, 3)."""
    r, p, y = (np.radians(np.asarray(a, dtype=float)) for a in (roll_deg, pitch_deg, yaw_deg))
    r, p, y = np.broadcast_arrays(r, p, y)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    m = np.empty(r.shape + (3, 3))
    m[..., 0, 0] = cy * cp
    m[..., 0, 1] = cy * sp * sr - sy * cr
    m[..., 0, 2] = cy * sp * cr + sy * sr
    m[..., 1, 0] = sy * cp
    m[..., 1, 1] = sy * sp * sr + cy * cr
    m[..., 1, 2] = sy * sp * cr - cy * sr
    m[..., 2, 0] = -sp
    m[..., 2, 1] = cp * sr
    m[..., 2, 2] = cp * cr
    return m


@dataclass(frozen=True)
class IkResult:
    """Joint angles (deg, NaN where not OK) and a status per target."""

    angles_deg: np.ndarray
    status: np.ndarray

    @property
    def ok(self) -> np.ndarray:
        return self.status == OK


def leg_fk(lengths, q_rad) -> np.ndarray:
    """Eq 2 for link lengths (coxa, femur, tibia) in any unit and the paper's
    joint angles in radians ((..., 3)): the foot in the leg frame {0}, in
    the unit of the lengths."""
    l1, l2, l3 = lengths
    q = np.asarray(q_rad, dtype=float)
    t1, t2, t23 = q[..., 0], q[..., 1], q[..., 1] - q[..., 2]
    rho = l1 + l2 * np.cos(t2) + l3 * np.cos(t23)
    z = l2 * np.sin(t2) + l3 * np.sin(t23)
    return np.stack([np.cos(t1) * rho, np.sin(t1) * rho, z], axis=-1)


class Kinematics:
    """Reference kinematics for one robot description."""

    def __init__(self, rb: robot_mod.Robot | None = None):
        self.robot = rb if rb is not None else robot_mod.load()
        self.coxa_mm, self.femur_mm, self.tibia_mm = self.robot.link_lengths_mm
        self.limits_deg = np.array(self.robot.joint_limits_deg(), dtype=float)  # (3, 2)
        legs = self.robot.legs
        self.mount_xy_mm = np.array([[l.mount_x_mm, l.mount_y_mm] for l in legs], dtype=float)
        self.mount_yaw_deg = np.array([l.mount_yaw_deg for l in legs], dtype=float)
        self.dirs = np.array([l.dirs for l in legs], dtype=float)
        self.trim_ticks = np.array([l.trim_ticks for l in legs], dtype=float)
        s = self.robot.raw["servo"]
        self.centre_ticks = float(s["centre_ticks"])
        self.min_ticks = float(s["min_ticks"])
        self.max_ticks = float(s["max_ticks"])
        self.angle_at_centre_deg = np.array(self.robot.angle_at_centre_deg(), dtype=float)
        st = self.robot.raw["stance"]
        self.stance_radius_mm = float(st["foot_radius_mm"])
        self.stance_height_mm = float(st["body_height_mm"])

    # ---- one leg, leg frame {0} --------------------------------------------
    @property
    def reach_mm(self) -> tuple[float, float]:
        """(inner, outer) distance from the femur joint that the foot can have."""
        return abs(self.femur_mm - self.tibia_mm), self.femur_mm + self.tibia_mm

    def fk(self, angles_deg) -> np.ndarray:
        """Eq 2: joint angles (deg, (..., 3)) -> foot in the leg frame (mm)."""
        return leg_fk((self.coxa_mm, self.femur_mm, self.tibia_mm), np.radians(np.asarray(angles_deg, dtype=float)))

    def within_limits(self, angles_deg) -> np.ndarray:
        q = np.asarray(angles_deg, dtype=float)
        lo, hi = self.limits_deg[:, 0], self.limits_deg[:, 1]
        return np.all((q >= lo) & (q <= hi), axis=-1)

    def ik(self, foot_mm, reach_tol_mm: float = REACH_TOL_MM, check_limits: bool = True) -> IkResult:
        """Foot in the leg frame (mm, (..., 3)) -> knee-up joint angles (deg).

        ``check_limits=False`` classifies by reach only (angles outside the
        joint limits are then returned with status OK)."""
        p = np.asarray(foot_mm, dtype=float)
        x, y, z = p[..., 0], p[..., 1], p[..., 2]
        l2, l3 = self.femur_mm, self.tibia_mm
        r = np.hypot(x, y) - self.coxa_mm
        d2 = r * r + z * z
        outer2 = (l2 + l3) ** 2
        slack = 2.0 * (l2 + l3) * reach_tol_mm
        reach_bad = (outer2 - d2 < -slack) | (d2 < (l2 - l3) ** 2) | ~np.isfinite(d2)
        d2c = np.minimum(d2, outer2)  # within the slack: fully stretched
        cos3 = np.clip((d2c - l2 * l2 - l3 * l3) / (2.0 * l2 * l3), -1.0, 1.0)
        t3 = np.arccos(cos3)
        t2 = np.arctan2(z, r) + np.arctan2(l3 * np.sin(t3), l2 + l3 * cos3)
        t1 = np.arctan2(y, x)
        ang = np.degrees(np.stack([t1, t2, t3], axis=-1))
        # atan2 + atan2 can leave (-180, 180]: wrap like the firmware's bam sum.
        ang[..., 1] = (ang[..., 1] + 180.0) % 360.0 - 180.0
        in_limits = self.within_limits(ang) if check_limits else True
        status = np.where(reach_bad, OUT_OF_REACH, np.where(in_limits, OK, JOINT_LIMIT))
        ang = np.where((status == OK)[..., None], ang, np.nan)
        return IkResult(angles_deg=ang, status=status.astype(np.int8))

    # ---- body transforms, eqs 3-4 -------------------------------------------
    def _mount(self, leg_index):
        i = np.asarray(leg_index, dtype=int)
        if np.any((i < 0) | (i >= len(self.robot.legs))):
            raise ValueError(f"leg index must be 0..{len(self.robot.legs) - 1} (leg number - 1)")
        yaw = np.radians(self.mount_yaw_deg[i])
        return self.mount_xy_mm[i], np.cos(yaw), np.sin(yaw)

    def body_to_leg(self, leg_index, foot_mm, translation_mm=(0.0, 0.0, 0.0),
                    rpy_deg=(0.0, 0.0, 0.0)) -> np.ndarray:
        """Foot in {G} (or {B} with the default identity pose) -> leg frame.

        ``leg_index`` is 0-based (leg number - 1) and broadcasts with the
        points; the pose (translation of {B} in {G}, roll/pitch/yaw) too.
        """
        f = np.asarray(foot_mm, dtype=float)
        rt = np.swapaxes(rotation(*np.moveaxis(np.asarray(rpy_deg, dtype=float), -1, 0)), -1, -2)
        v = f - np.asarray(translation_mm, dtype=float)
        b = np.einsum("...ij,...j->...i", rt, v)
        m, c, s = self._mount(leg_index)
        dx, dy = b[..., 0] - m[..., 0], b[..., 1] - m[..., 1]
        return np.stack([c * dx + s * dy, -s * dx + c * dy, b[..., 2]], axis=-1)

    def leg_to_body(self, leg_index, foot_leg_mm, translation_mm=(0.0, 0.0, 0.0),
                    rpy_deg=(0.0, 0.0, 0.0)) -> np.ndarray:
        """Inverse of :meth:`body_to_leg`."""
        f = np.asarray(foot_leg_mm, dtype=float)
        m, c, s = self._mount(leg_index)
        b = np.stack([m[..., 0] + c * f[..., 0] - s * f[..., 1],
                      m[..., 1] + s * f[..., 0] + c * f[..., 1], f[..., 2]], axis=-1)
        r = rotation(*np.moveaxis(np.asarray(rpy_deg, dtype=float), -1, 0))
        return np.einsum("...ij,...j->...i", r, b) + np.asarray(translation_mm, dtype=float)

    # ---- servo ticks ----------------------------------------------------------
    def joints_to_ticks_exact(self, leg_index, angles_deg) -> np.ndarray:
        """Unrounded tick values (..., 3) for the servos of a leg."""
        i = np.asarray(leg_index, dtype=int)
        q = np.asarray(angles_deg, dtype=float)
        off = (q - self.angle_at_centre_deg) / self.robot.deg_per_tick
        return self.centre_ticks + self.dirs[i] * off + self.trim_ticks[i]

    def joints_to_ticks(self, leg_index, angles_deg) -> tuple[np.ndarray, np.ndarray]:
        """Nearest ticks and a status (OK or JOINT_LIMIT) per row."""
        t = np.floor(self.joints_to_ticks_exact(leg_index, angles_deg) + 0.5)
        in_range = np.all((t >= self.min_ticks) & (t <= self.max_ticks), axis=-1)
        ok = self.within_limits(angles_deg) & in_range
        return t.astype(np.int64), np.where(ok, OK, JOINT_LIMIT).astype(np.int8)

    def ticks_to_joints(self, leg_index, ticks) -> np.ndarray:
        i = np.asarray(leg_index, dtype=int)
        t = np.asarray(ticks, dtype=float)
        off = (t - self.centre_ticks - self.trim_ticks[i]) * self.dirs[i]
        return self.angle_at_centre_deg + off * self.robot.deg_per_tick

    # ---- default stance ([stance]) ---------------------------------------------
    def stance_foot_leg(self, radius_mm: float | None = None, height_mm: float | None = None) -> np.ndarray:
        r = self.stance_radius_mm if radius_mm is None else radius_mm
        h = self.stance_height_mm if height_mm is None else height_mm
        return np.array([r, 0.0, -h])

    def stance_feet_body(self, radius_mm: float | None = None, height_mm: float | None = None) -> np.ndarray:
        """(6, 3) feet of the default stance in {B}."""
        idx = np.arange(len(self.robot.legs))
        return self.leg_to_body(idx, np.broadcast_to(self.stance_foot_leg(radius_mm, height_mm), (len(idx), 3)))

    def stance_feet_world(self, radius_mm: float | None = None, height_mm: float | None = None) -> np.ndarray:
        """(6, 3) feet in {G} for a level body at the stance height: z = 0."""
        f = self.stance_feet_body(radius_mm, height_mm)
        f[:, 2] = 0.0
        return f
