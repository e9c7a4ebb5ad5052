"""Swing trajectories: two quintic segments joined at the apex (float reference).

The scheme is the firmware's (``firmware/core/quintic.h``). Normalised swing
time ``s`` runs from lift-off (0) through the apex (1/2) to touch-down (1).
Per joint the data are the lift-off angle ``a0`` and rate ``v0``, the apex
angle ``am`` and the touch-down angle ``a1`` and rate ``v1`` (rates per unit
``s``: the joint rate times the swing duration), with zero acceleration at both
ends. The two quintics meet at the apex with equal position, rate,
acceleration, jerk and snap: twelve conditions for twelve coefficients, whose
unique solution is linear in the data. With ``dm = am - a0``, ``d1 = a1 - a0``,
``u = 2s`` on the first half and ``w = 2 - 2s`` on the second::

    first half   a = a0 + dm P(u) + d1 Q(u) + v0 V(u) + v1 W(u)
    second half  a = a1 + (dm - d1) P(w) - d1 Q(w) - v0 W(w) - v1 V(w)

:func:`solve_coefficients` derives the polynomials from the twelve conditions
(a test checks the closed forms against it).
"""

from __future__ import annotations

import numpy as np

#: Polynomial coefficients (power 0..5) of the basis, times 96.
_P = np.array([0, 0, 0, 640, -800, 256], float) / 96.0
_Q = np.array([0, 0, 0, -200, 310, -110], float) / 96.0
_V = np.array([0, 48, 0, -172, 173, -49], float) / 96.0
_W = np.array([0, 0, 0, 52, -83, 31], float) / 96.0
_BASIS = np.stack([_P, _Q, _V, _W])  # (4, 6)


def _powers(u: np.ndarray, order: int) -> np.ndarray:
    """d^order/du^order of u^k for k = 0..5, shape u.shape + (6,)."""
    k = np.arange(6)
    fall = np.ones(6)
    for j in range(order):
        fall = fall * (k - j)
    e = np.clip(k - order, 0, None)
    return np.where(k >= order, fall * np.power(u[..., None], e), 0.0)


def basis(u, order: int = 0) -> np.ndarray:
    """P, Q, V, W (or their ``order``-th derivative in u) at u; shape u.shape + (4,)."""
    u = np.asarray(u, float)
    return _powers(u, order) @ _BASIS.T


def swing(s, a0, am, a1, v0, v1, order: int = 0) -> np.ndarray:
    """Angle (order 0), or its ``order``-th derivative in s, of the swing.

    ``s`` has any shape; the joint data broadcast against it (for example s of
    shape (n, 1) against data of shape (3,) gives (n, 3)).
    """
    s = np.asarray(s, float)
    a0, am, a1, v0, v1 = (np.asarray(x, float) for x in (a0, am, a1, v0, v1))
    dm, d1 = am - a0, a1 - a0
    first = s <= 0.5
    u = np.where(first, 2.0 * s, 0.0)
    w = np.where(first, 0.0, 2.0 - 2.0 * s)
    bu = basis(u, order) * (2.0 ** order)
    bw = basis(w, order) * ((-2.0) ** order)
    f1 = dm * bu[..., 0] + d1 * bu[..., 1] + v0 * bu[..., 2] + v1 * bu[..., 3]
    f2 = (dm - d1) * bw[..., 0] - d1 * bw[..., 1] - v0 * bw[..., 3] - v1 * bw[..., 2]
    if order == 0:
        f1 = f1 + a0
        f2 = f2 + a1
    return np.where(first, f1, f2)


def solve_coefficients(a0, am, a1, v0, v1) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients (power 0..5 in s) of both halves, from the twelve conditions."""
    def row(s, d, off):
        r = np.zeros(12)
        k = np.arange(6)
        fall = np.ones(6)
        for j in range(d):
            fall = fall * (k - j)
        r[off:off + 6] = np.where(k >= d, fall * float(s) ** np.clip(k - d, 0, None), 0.0)
        return r

    rows = [row(0, 0, 0), row(0, 1, 0), row(0, 2, 0), row(0.5, 0, 0), row(0.5, 0, 6)]
    rhs = [a0, v0, 0.0, am, am]
    for d in range(1, 5):
        rows.append(row(0.5, d, 0) - row(0.5, d, 6))
        rhs.append(0.0)
    rows += [row(1, 0, 6), row(1, 1, 6), row(1, 2, 6)]
    rhs += [a1, v1, 0.0]
    c = np.linalg.solve(np.array(rows), np.array(rhs, float))
    return c[:6], c[6:]


def smoothstep(u, order: int = 0) -> np.ndarray:
    """Rest-to-rest quintic 10u^3 - 15u^4 + 6u^5 (posture moves) or a derivative."""
    coef = np.array([0, 0, 0, 10, -15, 6], float)
    return _powers(np.asarray(u, float), order) @ coef
