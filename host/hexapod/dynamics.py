"""Leg dynamics: iterative Newton-Euler (paper eqs 14-15) and eq 16's terms.

Every function is vectorised over samples: joint arrays have shape (N, 3)
(or (3,) for one sample) in the paper's joint angles, in radians, chain order
coxa, femur, tibia. Results are SI: N m, N, m.

The chain is Table 1 in the modified (Craig) D-H convention of eq 1:
``alpha = (0, 90, 0, 0) deg``, ``a = (0, coxa, femur, tibia)``, ``d = 0`` and
D-H joint angles ``(t1, t2, -t3)``. Joint 3 turns about ``-z3`` in the
paper's angle, so its rate enters with sign -1 and its torque is ``-n3 . z3``:
every torque is positive when it drives its joint toward larger paper angle.
Link i's centre of mass lies on its x axis at ``com_frac * length``; inertias
are about the COM in the link's D-H axes ([mass] of the robot description).

Foot forces ``grf_N`` are the ground's reaction on the foot, in leg frame {0}
(z up); the base (coxa mount) may accelerate and rotate with the body.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import robot as robot_mod
from .kinematics import leg_fk

#: Samples per chunk: keeps the temporaries of one pass in cache.
_CHUNK = 1 << 15


@dataclass(frozen=True)
class LegModel:
    """Rigid-body model of one leg, built from the robot description."""

    a_m: np.ndarray            #: (4,) link lengths a_{i-1}, m
    alpha_rad: np.ndarray      #: (4,) link twists alpha_{i-1}
    axis_sign: np.ndarray      #: (3,) paper angle -> D-H angle sign
    mass_kg: np.ndarray        #: (3,) link masses
    com_m: np.ndarray          #: (3, 3) COM of link i in frame i
    inertia_kgm2: np.ndarray   #: (3, 3, 3) inertia of link i about its COM, frame i axes
    gravity_mps2: float

    def __post_init__(self):
        # The recursion's fast path relies on this structure (see leg_model).
        if np.any(self.com_m[:, 1:] != 0.0):
            raise ValueError("link centres of mass must lie on the links' x axes")
        off = self.inertia_kgm2 - np.stack([np.diag(np.diag(i)) for i in self.inertia_kgm2])
        if np.any(off != 0.0):
            raise ValueError("link inertias must be diagonal in the D-H axes")


def leg_model(rb: robot_mod.Robot | None = None) -> LegModel:
    """The leg model of the robot description (default ``shared/robot.toml``)."""
    rb = rb if rb is not None else robot_mod.load()
    lengths_m = np.array(rb.link_lengths_mm) / 1000.0
    m = rb.raw["mass"]
    names = robot_mod.JOINTS
    com = np.zeros((3, 3))
    com[:, 0] = [float(m[f"{n}_com_frac"]) * L for n, L in zip(names, lengths_m)]
    inertia = np.zeros((3, 3, 3))
    for i, n in enumerate(names):
        inertia[i] = np.diag([float(m[f"{n}_{ax}_kgm2"]) for ax in ("ixx", "iyy", "izz")])
    return LegModel(
        a_m=np.concatenate(([0.0], lengths_m)),
        alpha_rad=np.array([0.0, np.pi / 2, 0.0, 0.0]),
        axis_sign=np.array([1.0, 1.0, -1.0]),
        mass_kg=np.array(rb.link_masses_kg, dtype=float),
        com_m=com,
        inertia_kgm2=inertia,
        gravity_mps2=float(rb.raw["robot"]["gravity_mps2"]),
    )


# --- small vectorised helpers --------------------------------------------------

def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.stack((a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
                     a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]), axis=1)


def _as_samples(x, name: str) -> np.ndarray:
    arr = np.asarray(x, dtype=float)
    if arr.shape[-1:] != (3,):
        raise ValueError(f"{name}: last axis must have 3 entries, got shape {arr.shape}")
    return arr.reshape(-1, 3)


def link_rotations(model: LegModel, q_rad: np.ndarray) -> np.ndarray:
    """^{i-1}R_i for i = 1..3: shape (N, 3, 3, 3) (sample, link, row, col)."""
    th = q_rad * model.axis_sign
    c, s = np.cos(th), np.sin(th)
    ca, sa = np.cos(model.alpha_rad[:3]), np.sin(model.alpha_rad[:3])
    R = np.zeros(q_rad.shape[:1] + (3, 3, 3))
    # eq 1: Rx(alpha_{i-1}) Rz(theta_i)
    R[..., 0, 0] = c
    R[..., 0, 1] = -s
    R[..., 1, 0] = s * ca
    R[..., 1, 1] = c * ca
    R[..., 1, 2] = -sa
    R[..., 2, 0] = s * sa
    R[..., 2, 1] = c * sa
    R[..., 2, 2] = ca
    return R


def _vcross(a, b):
    """Cross product of component triples (x, y, z arrays)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _xcross(w, a: float):
    """w x (a, 0, 0)."""
    return (0.0, w[2] * a, -w[1] * a)


def _xcross2(w, a: float):
    """w x (w x (a, 0, 0))."""
    return (-(w[1] * w[1] + w[2] * w[2]) * a, w[0] * w[1] * a, w[0] * w[2] * a)


def _add(*vs):
    return tuple(sum(c) for c in zip(*vs))


def _rot(c, s, ca, sa, v):
    """^{i-1}R_i v = Rx(alpha) Rz(theta) v, componentwise."""
    u0, u1 = c * v[0] - s * v[1], s * v[0] + c * v[1]
    if sa == 0.0:
        return (u0, u1, v[2])
    if ca == 0.0:
        return (u0, -sa * v[2], sa * u1)
    return (u0, ca * u1 - sa * v[2], sa * u1 + ca * v[2])


def _rot_t(c, s, ca, sa, v):
    """^iR_{i-1} v, the transpose of :func:`_rot`."""
    if sa == 0.0:
        u1, u2 = v[1], v[2]
    elif ca == 0.0:
        u1, u2 = sa * v[2], -sa * v[1]
    else:
        u1, u2 = ca * v[1] + sa * v[2], -sa * v[1] + ca * v[2]
    return (c * v[0] + s * u1, -s * v[0] + c * u1, u2)


def _twist(alpha: float) -> tuple[float, float]:
    """cos and sin of a link twist, exact 0 and 1 at multiples of 90 degrees."""
    ca, sa = float(np.cos(alpha)), float(np.sin(alpha))
    return (0.0 if abs(ca) < 1e-12 else ca), (0.0 if abs(sa) < 1e-12 else sa)


def _newton_euler(model: LegModel, q, qd, qdd, grf, base_acc, base_omega, base_domega, g):
    """Eqs 14-15 on one chunk; vectors are (x, y, z) component arrays for speed.

    Uses the model's structure: each COM on its link's x axis, inertias
    diagonal in the D-H axes (checked by :class:`LegModel`)."""
    th = q * model.axis_sign
    cs = [(np.cos(th[:, i]), np.sin(th[:, i])) + _twist(model.alpha_rad[i]) for i in range(3)]
    w = tuple(base_omega[:, k] for k in range(3))
    dw = tuple(base_domega[:, k] for k in range(3))
    # Gravity as an upward acceleration of the base (Craig's trick).
    dv = (base_acc[:, 0], base_acc[:, 1], base_acc[:, 2] + g)
    Fs, Ns = [], []
    for i in range(3):
        a, rc = model.a_m[i], cs[i]
        dv = _rot_t(*rc, _add(_xcross(dw, a), _xcross2(w, a), dv) if a else dv)
        wr = _rot_t(*rc, w)
        rate = model.axis_sign[i] * qd[:, i]
        w = (wr[0], wr[1], wr[2] + rate)
        dwr = _rot_t(*rc, dw)
        # (wr x rate z) = (wr_y rate, -wr_x rate, 0)
        dw = (dwr[0] + wr[1] * rate, dwr[1] - wr[0] * rate, dwr[2] + model.axis_sign[i] * qdd[:, i])
        pc = model.com_m[i, 0]
        dvc = _add(_xcross(dw, pc), _xcross2(w, pc), dv)
        m = model.mass_kg[i]
        Fs.append((m * dvc[0], m * dvc[1], m * dvc[2]))
        ix, iy, iz = np.diag(model.inertia_kgm2[i])
        # I dw + w x I w, I diagonal
        Ns.append((ix * dw[0] + (iz - iy) * w[1] * w[2], iy * dw[1] + (ix - iz) * w[2] * w[0],
                   iz * dw[2] + (iy - ix) * w[0] * w[1]))
    # The foot pushes on the ground with -grf; express it in frame 3 (= frame 4 axes).
    if grf is None:
        f = (0.0, 0.0, 0.0)
    else:
        f = tuple(-grf[:, k] for k in range(3))
        for i in range(3):
            f = _rot_t(*cs[i], f)
    nm = (0.0, 0.0, 0.0)
    tau = np.empty((q.shape[0], 3))
    for i in (2, 1, 0):
        if i < 2:
            f, nm = _rot(*cs[i + 1], f), _rot(*cs[i + 1], nm)
        pc, a_next = model.com_m[i, 0], model.a_m[i + 1]
        # n_i = N_i + R n_{i+1} + Pc x F_i + P_{i+1} x R f_{i+1}, P along x
        F = Fs[i]
        nm = (Ns[i][0] + nm[0],
              Ns[i][1] + nm[1] - pc * F[2] - a_next * f[2],
              Ns[i][2] + nm[2] + pc * F[1] + a_next * f[1])
        f = (f[0] + F[0], f[1] + F[1], f[2] + F[2])
        tau[:, i] = model.axis_sign[i] * nm[2]
    return tau


def inverse_dynamics(model: LegModel, q_rad, qd_rad_s, qdd_rad_s2, grf_N=None, *,
                     base_acc_mps2=(0.0, 0.0, 0.0), base_omega_rad_s=(0.0, 0.0, 0.0),
                     base_domega_rad_s2=(0.0, 0.0, 0.0), gravity: bool = True) -> np.ndarray:
    """Joint torques (N m) by eqs 14-15: outward kinematics, inward forces.

    ``grf_N`` is the ground reaction on the foot in leg frame {0} (None: no
    contact). ``base_*`` are the coxa mount's linear acceleration, angular
    velocity and acceleration in frame {0}, constant or one row per sample.
    Returns shape (N, 3), or (3,) for single-sample input.
    """
    q = _as_samples(q_rad, "q_rad")
    qd = _as_samples(qd_rad_s, "qd_rad_s")
    qdd = _as_samples(qdd_rad_s2, "qdd_rad_s2")
    if not (q.shape == qd.shape == qdd.shape):
        raise ValueError(f"q, qd, qdd shapes differ: {q.shape}, {qd.shape}, {qdd.shape}")
    n = q.shape[0]
    grf = None if grf_N is None else np.broadcast_to(_as_samples(grf_N, "grf_N"), (n, 3))
    base = [np.broadcast_to(_as_samples(b, name), (n, 3)) for b, name in (
        (base_acc_mps2, "base_acc_mps2"), (base_omega_rad_s, "base_omega_rad_s"),
        (base_domega_rad_s2, "base_domega_rad_s2"))]
    g = model.gravity_mps2 if gravity else 0.0
    tau = np.empty((n, 3))
    for lo in range(0, n, _CHUNK):
        sl = slice(lo, min(n, lo + _CHUNK))
        tau[sl] = _newton_euler(model, q[sl], qd[sl], qdd[sl], None if grf is None else grf[sl],
                                base[0][sl], base[1][sl], base[2][sl], g)
    return tau[0] if np.ndim(q_rad) == 1 else tau


# --- eq 16 terms -------------------------------------------------------------------

def mass_matrix(model: LegModel, q_rad) -> np.ndarray:
    """M(q) of eq 16, (N, 3, 3): column j is the torque of a unit qdd_j alone."""
    q = _as_samples(q_rad, "q_rad")
    zero = np.zeros_like(q)
    cols = []
    for j in range(3):
        e = np.zeros_like(q)
        e[:, j] = 1.0
        cols.append(inverse_dynamics(model, q, zero, e, gravity=False))
    M = np.stack(cols, axis=2)
    return M[0] if np.ndim(q_rad) == 1 else M


def coriolis_centrifugal(model: LegModel, q_rad, qd_rad_s) -> np.ndarray:
    """V(q, qd) of eq 16 (N m): the torques of the rates alone."""
    q = _as_samples(q_rad, "q_rad")
    V = inverse_dynamics(model, q, _as_samples(qd_rad_s, "qd_rad_s"), np.zeros_like(q), gravity=False)
    return V[0] if np.ndim(q_rad) == 1 else V


def gravity_torques(model: LegModel, q_rad) -> np.ndarray:
    """G(q) of eq 16 (N m): the torques that hold the leg still against gravity."""
    q = _as_samples(q_rad, "q_rad")
    zero = np.zeros_like(q)
    G = inverse_dynamics(model, q, zero, zero)
    return G[0] if np.ndim(q_rad) == 1 else G


def foot_position(model: LegModel, q_rad) -> np.ndarray:
    """Foot in leg frame {0}, m (eq 2)."""
    p = leg_fk(model.a_m[1:], _as_samples(q_rad, "q_rad"))
    return p[0] if np.ndim(q_rad) == 1 else p


def foot_jacobian(model: LegModel, q_rad) -> np.ndarray:
    """d(foot position in {0}) / d(paper angles), (N, 3, 3), m/rad."""
    q = _as_samples(q_rad, "q_rad")
    c1, s1 = np.cos(q[:, 0]), np.sin(q[:, 0])
    q23 = q[:, 1] - q[:, 2]
    _, lc, lf, lt = model.a_m
    r = lc + lf * np.cos(q[:, 1]) + lt * np.cos(q23)
    dr2 = -lf * np.sin(q[:, 1]) - lt * np.sin(q23)
    dr3 = lt * np.sin(q23)
    J = np.empty((q.shape[0], 3, 3))
    J[:, 0] = np.stack((-s1 * r, c1 * dr2, c1 * dr3), axis=1)
    J[:, 1] = np.stack((c1 * r, s1 * dr2, s1 * dr3), axis=1)
    J[:, 2] = np.stack((np.zeros_like(r), lf * np.cos(q[:, 1]) + lt * np.cos(q23), -lt * np.cos(q23)), axis=1)
    return J[0] if np.ndim(q_rad) == 1 else J


def joint_torques(model: LegModel, q_rad, qd_rad_s, qdd_rad_s2, grf_N=None, **base) -> np.ndarray:
    """tau = M qdd + V + G - J^T F (eq 16), evaluated by one Newton-Euler pass."""
    return inverse_dynamics(model, q_rad, qd_rad_s, qdd_rad_s2, grf_N, **base)


def body_to_leg(leg: robot_mod.Leg, v_body) -> np.ndarray:
    """Rotate vectors from body axes into leg frame {0} axes (mount yaw)."""
    yaw = robot_mod.mount_yaw_rad(leg)
    c, s = np.cos(yaw), np.sin(yaw)
    v = np.asarray(v_body, dtype=float)
    return np.stack((c * v[..., 0] + s * v[..., 1], -s * v[..., 0] + c * v[..., 1], v[..., 2]), axis=-1)


def leg_base_motion(leg: robot_mod.Leg, body_acc_mps2, body_omega_rad_s, body_domega_rad_s2):
    """The coxa mount's acceleration and rotation, in leg frame {0}, for a body
    moving with the given linear acceleration of its origin and angular rates
    (body axes, one row per sample). Returns keyword arguments for
    :func:`inverse_dynamics`."""
    r = np.array([leg.mount_x_mm, leg.mount_y_mm, 0.0]) / 1000.0
    w = np.atleast_2d(np.asarray(body_omega_rad_s, dtype=float))
    dw = np.atleast_2d(np.asarray(body_domega_rad_s2, dtype=float))
    a = np.atleast_2d(np.asarray(body_acc_mps2, dtype=float))
    n = max(len(w), len(dw), len(a))
    w, dw, a = (np.broadcast_to(x, (n, 3)) for x in (w, dw, a))
    rr = np.broadcast_to(r, (n, 3))
    acc = a + _cross(dw, rr) + _cross(w, _cross(w, rr))
    return {"base_acc_mps2": body_to_leg(leg, acc), "base_omega_rad_s": body_to_leg(leg, w),
            "base_domega_rad_s2": body_to_leg(leg, dw)}
