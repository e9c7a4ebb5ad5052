"""Foot force distribution: body wrench (eq 17), equilibrium (eqs 18-19),
minimum-norm forces (eq 20), and a friction-cone constrained distribution.

Sign convention: forces here are the ground's reactions on the feet (normal
force > 0 when a foot pushes down). The body wrench ``W`` is what the support
feet must supply to the robot, ``W = [M (a - g), I dw + w x I w]`` about the
centre of mass, so ``C @ f = W``. The paper's eq 19 writes ``C F = -W`` with
``F = -f``, the feet's push on the ground; its eq 17 values (M a_x, M a_y,
M g, 0, 0, 0) are this ``W``.

Arrays are vectorised over samples: foot positions ``(N, L, 3)`` in metres
relative to the centre of mass, support flags ``(N, L)``, wrenches ``(N, 6)``.

The constrained distribution minimises the same norm subject to equilibrium,
``f_z >= 0`` and ``|f_xy| <= mu f_z``, a second-order cone per foot. It is
solved with Clarabel (an interior-point conic solver maintained on PyPI):
unlike QP-only solvers it takes the friction cone exactly instead of a
pyramid, and reports infeasibility reliably. Where the minimum-norm answer
already satisfies the constraints it is the constrained optimum too, so the
solver runs only on the violating samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import clarabel
import numpy as np
from scipy import sparse

from . import robot as robot_mod

#: Constraint slack (N) below which a minimum-norm force counts as feasible.
VIOLATION_TOL_N = 1e-9


def body_inertia_kgm2(rb: robot_mod.Robot | None = None) -> np.ndarray:
    """Body inertia about its centre of mass, body axes ([mass])."""
    rb = rb if rb is not None else robot_mod.load()
    m = rb.raw["mass"]
    return np.diag([float(m[f"body_{a}_kgm2"]) for a in ("ixx", "iyy", "izz")])


def body_wrench(mass_kg: float, acc_mps2, *, gravity_mps2: float, inertia_kgm2=None,
                omega_rad_s=None, domega_rad_s2=None) -> np.ndarray:
    """Eq 17 with the body's acceleration: (N, 6) [force N, moment N m].

    ``acc_mps2`` is the centre of mass's acceleration (N, 3) or (3,), z up;
    the angular terms are omitted unless ``inertia_kgm2`` is given.
    """
    if not mass_kg > 0:
        raise ValueError(f"mass_kg must be positive, got {mass_kg}")
    a = np.atleast_2d(np.asarray(acc_mps2, dtype=float))
    if a.shape[-1] != 3:
        raise ValueError(f"acc_mps2: last axis must have 3 entries, got {a.shape}")
    W = np.zeros((a.shape[0], 6))
    W[:, :3] = mass_kg * a
    W[:, 2] += mass_kg * gravity_mps2
    if inertia_kgm2 is not None:
        I = np.asarray(inertia_kgm2, dtype=float)
        w = np.broadcast_to(np.zeros(3) if omega_rad_s is None else omega_rad_s, a.shape)
        dw = np.broadcast_to(np.zeros(3) if domega_rad_s2 is None else domega_rad_s2, a.shape)
        W[:, 3:] = dw @ I.T + np.cross(w, w @ I.T)
    return W


def _legs_first(a: np.ndarray) -> np.ndarray:
    """(N, L) -> contiguous (L, N)."""
    return np.ascontiguousarray(np.swapaxes(a, 0, 1))


def _check_feet(feet_m, support):
    p = np.asarray(feet_m, dtype=float)
    if p.ndim == 2:
        p = p[None]
    if p.ndim != 3 or p.shape[2] != 3:
        raise ValueError(f"feet_m must have shape (N, L, 3), got {np.shape(feet_m)}")
    if support is None:
        s = np.ones(p.shape[:2], dtype=bool)
    else:
        s = np.asarray(support, dtype=bool)
        if s.ndim == 1:
            s = s[None]
        s = np.broadcast_to(s, p.shape[:2])
    sT = _legs_first(s)
    n_support = sT.sum(axis=0)
    bad = np.flatnonzero((n_support < 3) | (n_support > 6))
    if bad.size:
        raise ValueError(f"sample {bad[0]}: {n_support[bad[0]]} support legs; "
                         "the equilibrium needs 3 to 6")
    # C has rank 6 unless the support feet lie on one line: then the scatter
    # matrix of the feet has rank 1 and its second invariant vanishes.
    w = sT.astype(float)
    pT = [_legs_first(p[..., k]) for k in range(3)]
    d = [(c - (c * w).sum(axis=0) / n_support) * w for c in pT]
    S = [[(d[a] * d[b]).sum(axis=0) for b in range(3)] for a in range(3)]
    tr = S[0][0] + S[1][1] + S[2][2]
    inv2 = S[0][0] * S[1][1] + S[0][0] * S[2][2] + S[1][1] * S[2][2] - S[0][1] ** 2 - S[0][2] ** 2 - S[1][2] ** 2
    bad = np.flatnonzero(~(inv2 > 1e-10 * tr ** 2))
    if bad.size:
        raise ValueError(f"sample {bad[0]}: the support feet are collinear, "
                         "the equilibrium matrix has rank < 6")
    return p, s


def equilibrium_matrix(feet_m, support=None) -> np.ndarray:
    """Eq 18's C, (N, 6, 3L): force rows then moment rows (r x f) about the COM.

    Columns of legs not in ``support`` are zero, so the same matrix serves any
    set of 3 to 6 support legs at their actual foot positions.
    """
    p, s = _check_feet(feet_m, support)
    n, L, _ = p.shape
    C = np.zeros((n, 6, L, 3))
    eye = np.eye(3)
    C[:, :3] = eye[None, :, None, :]
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    # rows of r x f: (y fz - z fy, z fx - x fz, x fy - y fx)
    C[:, 3, :, 1], C[:, 3, :, 2] = -z, y
    C[:, 4, :, 0], C[:, 4, :, 2] = z, -x
    C[:, 5, :, 0], C[:, 5, :, 1] = -y, x
    C *= s[:, None, :, None]
    return C.reshape(n, 6, 3 * L)


def min_norm_forces(feet_m, W, support=None) -> np.ndarray:
    """Eq 20, ``f = C^T (C C^T)^-1 W``: (N, L, 3) reaction forces, zero on swing legs.

    Solved in closed form per sample. With ``lam = (C C^T)^-1 W`` split into
    force and moment parts, ``f_i = lam_F + lam_M x r_i``; eliminating lam_F
    leaves ``S lam_M = W_M - c x W_F`` with ``c`` the feet's centroid and
    ``S = sum(|d|^2 I - d d^T)``, d = r - c, a 3x3 system solved by its adjugate.
    """
    p, s = _check_feet(feet_m, support)
    n = p.shape[0]
    Wa = np.broadcast_to(np.atleast_2d(np.asarray(W, dtype=float)), (n, 6))
    w = _legs_first(s).astype(float)
    k = w.sum(axis=0)
    r = [_legs_first(p[..., a]) * w for a in range(3)]
    c = [ra.sum(axis=0) / k for ra in r]
    d = [(ra - ca) * w for ra, ca in zip(r, c)]
    Q = {(a, b): (d[a] * d[b]).sum(axis=0) for a in range(3) for b in range(a, 3)}
    tr = Q[0, 0] + Q[1, 1] + Q[2, 2]
    S00, S11, S22 = tr - Q[0, 0], tr - Q[1, 1], tr - Q[2, 2]
    S01, S02, S12 = -Q[0, 1], -Q[0, 2], -Q[1, 2]
    WF = [Wa[:, 0], Wa[:, 1], Wa[:, 2]]
    cxF = _vcross3(c, WF)
    b = [Wa[:, 3 + a] - cxF[a] for a in range(3)]
    # adjugate of the symmetric S
    A00, A11, A22 = S11 * S22 - S12 ** 2, S00 * S22 - S02 ** 2, S00 * S11 - S01 ** 2
    A01, A02, A12 = S02 * S12 - S01 * S22, S01 * S12 - S02 * S11, S01 * S02 - S00 * S12
    det = S00 * A00 + S01 * A01 + S02 * A02
    lm = [(A00 * b[0] + A01 * b[1] + A02 * b[2]) / det,
          (A01 * b[0] + A11 * b[1] + A12 * b[2]) / det,
          (A02 * b[0] + A12 * b[1] + A22 * b[2]) / det]
    # lam_F = W_F / k - lam_M x c, so f = lam_F + lam_M x r = W_F / k + lam_M x d
    f = np.empty(p.shape)
    for a, comp in enumerate(_vcross3(lm, d)):
        f[..., a] = np.swapaxes((WF[a] / k + comp) * w, 0, 1)
    return f


def _vcross3(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@dataclass
class Violations:
    """How far forces are from unilateral contact and the friction cone."""

    normal_deficit_N: np.ndarray    #: (N,) largest pull (-f_z) on a support foot, >= 0
    friction_excess_N: np.ndarray   #: (N,) largest |f_xy| - mu f_z, >= 0
    friction_ratio: np.ndarray      #: (N,) largest |f_xy| / f_z over support feet (inf if f_z <= 0)

    @property
    def violated(self) -> np.ndarray:
        return (self.normal_deficit_N > VIOLATION_TOL_N) | (self.friction_excess_N > VIOLATION_TOL_N)


def violations(forces_N, support, mu: float | None) -> Violations:
    """Per-sample constraint violation of a force distribution (N, L, 3)."""
    f = np.asarray(forces_N, dtype=float)
    s = np.broadcast_to(np.asarray(support, dtype=bool), f.shape[:2])
    # legs-first copies: reductions over the short leg axis are then fast
    s = _legs_first(s)
    fx, fy, fz = (_legs_first(f[..., k]) for k in range(3))
    ft = np.hypot(fx, fy)
    deficit = np.maximum(0.0, -np.where(s, fz, np.inf).min(axis=0))
    if mu is None:
        excess = np.zeros(len(f))
    else:
        excess = np.maximum(0.0, np.where(s, ft - mu * fz, -np.inf).max(axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(s, np.where(fz > 0, ft / fz, np.inf), 0.0).max(axis=0)
    return Violations(deficit, excess, ratio)


class _ConeQP:
    """One Clarabel solver per support-leg count, reused with new data.

    Variables are the support feet's forces (fx, fy, fz per foot); rows are
    the six equilibrium equations (zero cone), then per foot either
    ``s = fz >= 0`` or ``s = (mu fz, fx, fy)`` in a second-order cone. The
    sparsity pattern is fixed, so each sample only rewrites the nonzeros
    and the right-hand side (no presolve, explicit zeros kept).
    """

    #: Equilibrium rows of the columns fx, fy, fz of one foot (force row, then
    #: the two moment rows of r x f, ascending as CSC wants them).
    _EQ_ROWS = ((0, 4, 5), (1, 3, 5), (2, 3, 4))

    def __init__(self, k: int, mu: float | None):
        self.k, self.mu = k, mu
        n_cone = k if mu is None else 3 * k
        indices, eq_pos, cone_pos, cone_val, indptr = [], [], [], [], []
        for leg in range(k):
            for c in range(3):
                indptr.append(len(indices))          # column 3 leg + c starts here
                eq_pos += range(len(indices), len(indices) + 3)
                indices += self._EQ_ROWS[c]
                if mu is None and c == 2:
                    cone_row, val = 6 + leg, -1.0                       # s = fz
                elif mu is not None:
                    # s = (mu fz, fx, fy): fz -> row 0 of the foot's cone, fx -> 1, fy -> 2
                    cone_row, val = 6 + 3 * leg + (c + 1) % 3, (-mu if c == 2 else -1.0)
                else:
                    continue
                cone_pos.append(len(indices))
                cone_val.append(val)
                indices.append(cone_row)
        indptr.append(len(indices))
        self._indices, self._indptr = np.array(indices), np.array(indptr)
        self._eq_pos, self._cone_pos, self._cone_val = np.array(eq_pos), np.array(cone_pos), np.array(cone_val)
        self._shape = (6 + n_cone, 3 * k)
        self._cones = ([clarabel.ZeroConeT(6), clarabel.NonnegativeConeT(k)] if mu is None
                       else [clarabel.ZeroConeT(6)] + [clarabel.SecondOrderConeT(3)] * k)
        self._b = np.zeros(6 + n_cone)
        self._solver = None

    def solve(self, p_support: np.ndarray, W: np.ndarray):
        x, y, z = p_support[:, 0], p_support[:, 1], p_support[:, 2]
        one = np.ones_like(x)
        data = np.empty(len(self._indices))
        data[self._eq_pos] = np.stack((one, z, -y, one, -z, x, one, y, -x), axis=1).ravel()
        data[self._cone_pos] = self._cone_val
        self._b[:6] = W
        if self._solver is None:
            settings = clarabel.DefaultSettings()
            settings.verbose = False
            settings.presolve_enable = False
            settings.input_sparse_dropzeros = False
            A = sparse.csc_matrix((data, self._indices, self._indptr), shape=self._shape)
            P = sparse.identity(3 * self.k, format="csc")
            self._solver = clarabel.DefaultSolver(P, np.zeros(3 * self.k), A, self._b, self._cones, settings)
        else:
            self._solver.update(A=data, b=self._b)
        sol = self._solver.solve()
        if sol.status not in (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved):
            return None
        return np.asarray(sol.x).reshape(self.k, 3)


@dataclass
class Distribution:
    """Result of :func:`constrained_forces`."""

    forces_N: np.ndarray      #: (N, L, 3); NaN where no force distribution exists
    min_norm_N: np.ndarray    #: (N, L, 3) eq 20's answer
    solved: np.ndarray        #: (N,) bool: the conic solver ran on this sample
    feasible: np.ndarray      #: (N,) bool: a distribution within the limits exists
    min_norm_violations: Violations


def constrained_forces(feet_m, W, support=None, *, mu: float | None = None,
                       min_norm_N=None) -> Distribution:
    """Minimum-norm forces with ``f_z >= 0`` and, if ``mu`` is given, the friction cone."""
    if mu is not None and not mu > 0:
        raise ValueError(f"friction coefficient must be positive, got {mu}")
    if min_norm_N is None:
        p, s = _check_feet(feet_m, support)
        f0 = min_norm_forces(p, W, s)
    else:
        # the caller's min_norm_forces call has checked these feet
        p, f0 = np.asarray(feet_m, dtype=float), np.asarray(min_norm_N, dtype=float)
        s = np.broadcast_to(np.asarray(support, dtype=bool), p.shape[:2])
        if f0.shape != p.shape:
            raise ValueError(f"min_norm_N shape {f0.shape} does not match feet {p.shape}")
    Wa = np.broadcast_to(np.atleast_2d(np.asarray(W, dtype=float)), (p.shape[0], 6))
    viol = violations(f0, s, mu)
    idx = np.flatnonzero(viol.violated)
    f = f0.copy()
    feasible = np.ones(len(f), dtype=bool)
    solvers: dict[int, _ConeQP] = {}
    for i in idx:
        legs = np.flatnonzero(s[i])
        if len(legs) not in solvers:
            solvers[len(legs)] = _ConeQP(len(legs), mu)
        qp = solvers[len(legs)]
        x = qp.solve(p[i, legs], Wa[i])
        f[i] = 0.0
        if x is None:
            f[i], feasible[i] = np.nan, False
        else:
            f[i, legs] = x
    solved = np.zeros(len(f), dtype=bool)
    solved[idx] = True
    return Distribution(f, f0, solved, feasible, viol)


def violation_intervals(t_s, violated) -> list[tuple[float, float]]:
    """Contiguous runs of violated samples as (start, end) times."""
    v = np.asarray(violated, dtype=bool).astype(np.int8)
    t = np.asarray(t_s, dtype=float)
    edges = np.diff(np.concatenate(([0], v, [0])))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(t[a]), float(t[b])) for a, b in zip(starts, ends)]


def violation_report(t_s, viol: Violations, mu: float | None) -> str:
    """Text summary: when and by how much eq 20 breaks the contact limits."""
    v = viol.violated
    lines = [f"min-norm (eq 20) violates the limits on {v.sum()} of {v.size} samples "
             f"({100.0 * v.mean():.2f} %)"]
    lines.append(f"  unilateral: {np.count_nonzero(viol.normal_deficit_N > VIOLATION_TOL_N)} samples pull, "
                 f"worst {viol.normal_deficit_N.max():.3f} N")
    if mu is not None:
        finite = viol.friction_ratio[np.isfinite(viol.friction_ratio)]
        worst = finite.max() if finite.size else 0.0
        lines.append(f"  friction mu={mu:g}: {np.count_nonzero(viol.friction_excess_N > VIOLATION_TOL_N)} "
                     f"samples outside the cone, worst excess {viol.friction_excess_N.max():.3f} N, "
                     f"worst |f_xy|/f_z {worst:.3f}")
    runs = violation_intervals(t_s, v)
    for a, b in runs[:10]:
        lines.append(f"  {a:.3f} .. {b:.3f} s")
    if len(runs) > 10:
        lines.append(f"  ... {len(runs) - 10} more intervals")
    return "\n".join(lines)


def stability_margin(feet_xy_m, support, com_xy_m=(0.0, 0.0)) -> np.ndarray:
    """Static stability margin (m): signed distance from the COM's ground
    projection to the nearest edge of the support polygon, positive inside.

    Hull edges are the foot pairs with every other support foot on one side.
    """
    p = np.asarray(feet_xy_m, dtype=float)
    s = np.asarray(support, dtype=bool)
    n, L = s.shape
    # legs-first (L, N) copies: reductions over the short leg axis are then fast
    x, y, sT = _legs_first(p[..., 0]), _legs_first(p[..., 1]), _legs_first(s)
    c = np.broadcast_to(np.asarray(com_xy_m, dtype=float), (n, 2))
    best = np.full(n, np.inf)
    tol = 1e-12
    for i in range(L):
        for j in range(i + 1, L):
            ok = sT[i] & sT[j]
            if not ok.any():
                continue
            dx, dy = x[j] - x[i], y[j] - y[i]
            length = np.hypot(dx, dy)
            ok &= length > 1e-9
            # side of every foot (unnormalised), swing feet count as on the line
            side = np.where(sT, (y - y[i]) * dx - (x - x[i]) * dy, 0.0)
            left = side.min(axis=0) >= -tol
            right = side.max(axis=0) <= tol
            dist_c = ((c[:, 1] - y[i]) * dx - (c[:, 0] - x[i]) * dy) / np.where(ok, length, 1.0)
            signed = np.where(left, dist_c, -dist_c)
            best = np.where(ok & (left | right), np.minimum(best, signed), best)
    return best
