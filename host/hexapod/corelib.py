"""ctypes binding to the portable firmware core (``libhexcore.so``).

The same C that runs on the ATmega644P, built for the PC by ``make native``
(:func:`hexapod.paths.core_library`, honours ``$HEXAPOD_BUILD``). Other
modules reuse :func:`load` and add their own prototypes with :func:`declare`.

Units follow the firmware: positions int16 Q4 mm (16 per mm), angles int16
bam (65536 per turn), statuses ``kin_status_t`` (0 OK, 1 out of reach,
2 joint limit, 3 bad argument).
"""

from __future__ import annotations

import ctypes as C
from functools import lru_cache
from pathlib import Path

import numpy as np

from . import paths

Q4_PER_MM = 16
BAM_PER_TURN = 65536
KIN_BAD_ARG = 3


class CoreLibraryMissing(FileNotFoundError):
    """libhexcore.so has not been built (run `make native`)."""


class Vec(C.Structure):
    _fields_ = [("x", C.c_int16), ("y", C.c_int16), ("z", C.c_int16)]


class Joints(C.Structure):
    _fields_ = [("t1", C.c_int16), ("t2", C.c_int16), ("t3", C.c_int16)]


class Pose(C.Structure):
    _fields_ = [("rt_q14", (C.c_int16 * 3) * 3), ("t_q4mm", Vec)]


_i16p = np.ctypeslib.ndpointer(dtype=np.int16, flags="C_CONTIGUOUS")
_u8p = np.ctypeslib.ndpointer(dtype=np.uint8, flags="C_CONTIGUOUS")
_u16p = np.ctypeslib.ndpointer(dtype=np.uint16, flags="C_CONTIGUOUS")

# name: (restype, argtypes)
_KIN_PROTOTYPES = {
    "kin_leg_ik": (C.c_int, [C.POINTER(Vec), C.POINTER(Joints)]),
    "kin_leg_fk": (None, [C.POINTER(Joints), C.POINTER(Vec)]),
    "kin_joints_check": (C.c_int, [C.POINTER(Joints)]),
    "kin_pose_prepare": (None, [C.POINTER(Pose), C.POINTER(Vec), C.c_int16, C.c_int16, C.c_int16]),
    "kin_pose_identity": (None, [C.POINTER(Pose)]),
    "kin_body_to_leg": (C.c_int, [C.POINTER(Pose), C.c_uint8, C.POINTER(Vec), C.POINTER(Vec)]),
    "kin_leg_to_body": (C.c_int, [C.POINTER(Pose), C.c_uint8, C.POINTER(Vec), C.POINTER(Vec)]),
    "kin_joints_to_ticks": (C.c_int, [C.c_uint8, C.POINTER(Joints), _u16p]),
    "kin_ticks_to_joints": (None, [C.c_uint8, _u16p, C.POINTER(Joints)]),
    "kin_frame_joints": (C.c_int, [C.POINTER(Pose), C.POINTER(Vec * 6), C.POINTER(Joints * 6), C.POINTER(C.c_uint8)]),
    "kin_frame": (C.c_int, [C.POINTER(Pose), C.POINTER(Vec * 6), _u16p, C.POINTER(C.c_uint8)]),
    "kin_stance_foot_leg": (None, [C.c_int16, C.c_int16, C.POINTER(Vec)]),
    "kin_stance_foot_body": (C.c_int, [C.c_uint8, C.c_int16, C.c_int16, C.POINTER(Vec)]),
    "kin_stance_foot_world": (C.c_int, [C.c_uint8, C.c_int16, C.c_int16, C.POINTER(Vec)]),
    "kin_leg_mount": (C.c_int, [C.c_uint8, C.POINTER(Vec), C.POINTER(C.c_int16)]),
    "kin_batch_ik": (C.c_uint32, [_i16p, C.c_uint32, _i16p, _u8p]),
    "kin_batch_fk": (None, [_i16p, C.c_uint32, _i16p]),
    "kin_batch_body_to_leg": (C.c_uint32, [C.POINTER(Pose), _u8p, _i16p, C.c_uint32, _i16p, _u8p]),
    "fix_sin_q15": (C.c_int16, [C.c_int16]),
    "fix_cos_q15": (C.c_int16, [C.c_int16]),
    "fix_atan2_bam": (C.c_int16, [C.c_int32, C.c_int32]),
    "fix_sqrt_u32": (C.c_uint16, [C.c_uint32]),
}


def declare(lib: C.CDLL, prototypes: dict) -> None:
    """Set restype/argtypes for ``{name: (restype, [argtypes])}``."""
    for name, (res, args) in prototypes.items():
        fn = getattr(lib, name)
        fn.restype = res
        fn.argtypes = args


@lru_cache(maxsize=None)
def load(path: str | None = None) -> C.CDLL:
    """The core library with the kinematics prototypes declared."""
    p = Path(path) if path else paths.core_library()
    if not p.is_file():
        raise CoreLibraryMissing(f"{p} not found: run `make native` (or set HEXAPOD_BUILD)")
    lib = C.CDLL(str(p))
    declare(lib, _KIN_PROTOTYPES)
    return lib


# ---- unit helpers ------------------------------------------------------------
def mm_to_q4(mm) -> np.ndarray:
    """Nearest Q4 mm (int16); raises ValueError outside the int16 range."""
    q = np.floor(np.asarray(mm, dtype=float) * Q4_PER_MM + 0.5)
    if np.any(np.abs(q) > 32767):
        raise ValueError("position outside +/-2047 mm (Q4 int16)")
    return q.astype(np.int16)


def q4_to_mm(q) -> np.ndarray:
    return np.asarray(q, dtype=float) / Q4_PER_MM


def deg_to_bam(deg) -> np.ndarray:
    """Nearest bam, wrapped into int16 (one turn = 65536)."""
    b = np.floor(np.asarray(deg, dtype=float) * (BAM_PER_TURN / 360.0) + 0.5).astype(np.int64)
    return ((b + 32768) % BAM_PER_TURN - 32768).astype(np.int16)


def bam_to_deg(b) -> np.ndarray:
    return np.asarray(b, dtype=float) * (360.0 / BAM_PER_TURN)


# ---- kinematics wrappers -------------------------------------------------------
class CoreKinematics:
    """Firmware kinematics, vectorised over the batch entry points."""

    def __init__(self, lib: C.CDLL | None = None):
        self.lib = lib if lib is not None else load()

    @property
    def reach_tol_mm(self) -> float:
        return C.c_int16.in_dll(self.lib, "kin_reach_tol_q6mm").value / 64.0

    def ik_q4(self, feet_q4) -> tuple[np.ndarray, np.ndarray]:
        """(n, 3) Q4 targets -> ((n, 3) bam, (n,) status); rows not OK stay 0."""
        f = np.ascontiguousarray(np.asarray(feet_q4, dtype=np.int16).reshape(-1, 3))
        q = np.zeros_like(f)
        st = np.zeros(len(f), dtype=np.uint8)
        self.lib.kin_batch_ik(f, len(f), q, st)
        return q, st

    def fk_bam(self, q_bam) -> np.ndarray:
        q = np.ascontiguousarray(np.asarray(q_bam, dtype=np.int16).reshape(-1, 3))
        out = np.zeros_like(q)
        self.lib.kin_batch_fk(q, len(q), out)
        return out

    def pose(self, translation_q4=(0, 0, 0), roll_bam=0, pitch_bam=0, yaw_bam=0) -> Pose:
        p = Pose()
        t = Vec(*(int(v) for v in translation_q4))
        self.lib.kin_pose_prepare(C.byref(p), C.byref(t), int(roll_bam), int(pitch_bam), int(yaw_bam))
        return p

    def body_to_leg_q4(self, pose: Pose, leg_idx, feet_q4) -> tuple[np.ndarray, np.ndarray]:
        f = np.ascontiguousarray(np.asarray(feet_q4, dtype=np.int16).reshape(-1, 3))
        legs = np.ascontiguousarray(np.broadcast_to(np.asarray(leg_idx, dtype=np.uint8), (len(f),)))
        out = np.zeros_like(f)
        st = np.zeros(len(f), dtype=np.uint8)
        self.lib.kin_batch_body_to_leg(C.byref(pose), legs, f, len(f), out, st)
        return out, st

    def frame(self, pose: Pose, feet_q4) -> tuple[int, np.ndarray, int]:
        """kin_frame: (status, 18 ticks, bad leg). Ticks start as 0xFFFF so an
        untouched output is visible."""
        feet = (Vec * 6)(*(Vec(*(int(v) for v in row)) for row in np.asarray(feet_q4).reshape(6, 3)))
        ticks = np.full(18, 0xFFFF, dtype=np.uint16)
        bad = C.c_uint8(0xFF)
        st = self.lib.kin_frame(C.byref(pose), C.byref(feet), ticks, C.byref(bad))
        return int(st), ticks, int(bad.value)

    def frame_joints(self, pose: Pose, feet_q4) -> tuple[int, np.ndarray, int]:
        feet = (Vec * 6)(*(Vec(*(int(v) for v in row)) for row in np.asarray(feet_q4).reshape(6, 3)))
        q = (Joints * 6)()
        bad = C.c_uint8(0xFF)
        st = self.lib.kin_frame_joints(C.byref(pose), C.byref(feet), C.byref(q), C.byref(bad))
        arr = np.array([[j.t1, j.t2, j.t3] for j in q], dtype=np.int16)
        return int(st), arr, int(bad.value)

    def joints_to_ticks(self, leg_idx: int, q_bam) -> tuple[int, np.ndarray]:
        ticks = np.full(3, 0xFFFF, dtype=np.uint16)
        j = Joints(*(int(v) for v in q_bam))
        st = self.lib.kin_joints_to_ticks(int(leg_idx), C.byref(j), ticks)
        return int(st), ticks

    def ticks_to_joints(self, leg_idx: int, ticks) -> np.ndarray:
        t = np.ascontiguousarray(np.asarray(ticks, dtype=np.uint16))
        j = Joints()
        self.lib.kin_ticks_to_joints(int(leg_idx), t, C.byref(j))
        return np.array([j.t1, j.t2, j.t3], dtype=np.int16)

    def stance_foot(self, frame: str, leg_idx: int, radius_q4: int, height_q4: int) -> tuple[int, np.ndarray]:
        v = Vec()
        if frame == "leg":
            self.lib.kin_stance_foot_leg(int(radius_q4), int(height_q4), C.byref(v))
            st = 0
        elif frame == "body":
            st = self.lib.kin_stance_foot_body(int(leg_idx), int(radius_q4), int(height_q4), C.byref(v))
        elif frame == "world":
            st = self.lib.kin_stance_foot_world(int(leg_idx), int(radius_q4), int(height_q4), C.byref(v))
        else:
            raise ValueError(f"frame must be leg, body or world, not {frame!r}")
        return int(st), np.array([v.x, v.y, v.z], dtype=np.int16)
