"""Foot force distribution: statics, eq 20 as least squares, the constrained QP."""

import math

import numpy as np
import pytest

from hexapod import forces, robot

G = 9.81


@pytest.fixture(scope="module")
def rb():
    return robot.load()


def _stance_feet(rb, radius_m=None, height_m=None):
    """Default stance feet relative to the body centre, m, (6, 3)."""
    st = rb.raw["stance"]
    r = radius_m if radius_m is not None else st["foot_radius_mm"] / 1000.0
    h = height_m if height_m is not None else st["body_height_mm"] / 1000.0
    return np.array([[l.mount_x_mm / 1000.0 + r * math.cos(math.radians(l.mount_yaw_deg)),
                      l.mount_y_mm / 1000.0 + r * math.sin(math.radians(l.mount_yaw_deg)), -h] for l in rb.legs])


def _weight(rb):
    return forces.body_wrench(rb.total_mass_kg, [0.0, 0.0, 0.0], gravity_mps2=rb.raw["robot"]["gravity_mps2"])


def test_standing_still_forces_carry_the_weight(rb):
    feet = _stance_feet(rb)
    W = _weight(rb)
    f = forces.min_norm_forces(feet, W)[0]
    np.testing.assert_allclose(f.sum(axis=0), [0.0, 0.0, rb.total_mass_kg * G], atol=1e-9)
    np.testing.assert_allclose(np.cross(feet, f).sum(axis=0), 0.0, atol=1e-9)
    # The default stance is symmetric left/right and front/rear: equal shares.
    np.testing.assert_allclose(f[:, 2], rb.total_mass_kg * G / 6, rtol=1e-9)


def test_symmetric_stance_gives_mirrored_forces(rb):
    feet = _stance_feet(rb)
    feet[[0, 5], 0] += 0.02            # front feet further forward, both sides alike
    f = forces.min_norm_forces(feet, _weight(rb))[0]
    # mirror pairs across x-z: LF-RF, LM-RM, LR-RR
    for a, b in ((0, 5), (1, 4), (2, 3)):
        np.testing.assert_allclose(f[a] * [1, -1, 1], f[b], atol=1e-9)
    assert f[0, 2] < f[2, 2]           # the COM is nearer the rear feet


def test_tripod_statics_by_hand(rb):
    feet = _stance_feet(rb)
    tripod = np.array([1, 0, 1, 0, 1, 0], bool)
    f = forces.min_norm_forces(feet, _weight(rb), tripod)[0]
    assert np.all(f[~tripod] == 0.0)
    # Three vertical forces on a triangle holding M g at the origin: solve the
    # 3x3 lever rule directly.
    p = feet[tripod]
    A = np.vstack((np.ones(3), p[:, 1], p[:, 0]))
    fz = np.linalg.solve(A, [rb.total_mass_kg * G, 0.0, 0.0])
    np.testing.assert_allclose(f[tripod, 2], fz, rtol=1e-9)


def test_pseudo_inverse_is_the_least_squares_minimum_norm(rb):
    rng = np.random.default_rng(5)
    n = 300
    feet = _stance_feet(rb)[None] + rng.normal(0, 0.02, (n, 6, 3))
    support = rng.random((n, 6)) < 0.7
    support[:, [0, 2, 4]] |= support.sum(axis=1, keepdims=True) < 3
    W = forces.body_wrench(rb.total_mass_kg, rng.normal(0, 2.0, (n, 3)), gravity_mps2=G,
                           inertia_kgm2=forces.body_inertia_kgm2(rb),
                           omega_rad_s=rng.normal(0, 1, (n, 3)), domega_rad_s2=rng.normal(0, 5, (n, 3)))
    f = forces.min_norm_forces(feet, W, support)
    C = forces.equilibrium_matrix(feet, support)
    for i in range(0, n, 7):
        ref = np.linalg.lstsq(C[i], W[i], rcond=None)[0]
        np.testing.assert_allclose(f[i].ravel(), ref, atol=1e-9)


def test_body_acceleration_enters_the_wrench(rb):
    M = rb.total_mass_kg
    W = forces.body_wrench(M, [[0.5, -0.2, 1.0]], gravity_mps2=G,
                           inertia_kgm2=np.diag([1.0, 2.0, 3.0]), omega_rad_s=[[0.0, 0.0, 1.0]],
                           domega_rad_s2=[[1.0, 0.0, 0.0]])
    np.testing.assert_allclose(W[0], [0.5 * M, -0.2 * M, M * (G + 1.0), 1.0, 0.0, 0.0])
    f = forces.min_norm_forces(_stance_feet(rb), W)[0]
    np.testing.assert_allclose(f.sum(axis=0), W[0, :3], atol=1e-9)


def test_bad_support_sets_are_refused(rb):
    feet = _stance_feet(rb)
    with pytest.raises(ValueError, match="3 to 6"):
        forces.min_norm_forces(feet, _weight(rb), np.array([1, 1, 0, 0, 0, 0], bool))
    line = np.array([[x, 0.0, -0.09] for x in (-0.1, 0.0, 0.1)])
    with pytest.raises(ValueError, match="collinear"):
        forces.min_norm_forces(line, _weight(rb))
    with pytest.raises(ValueError, match="positive"):
        forces.constrained_forces(feet, _weight(rb), mu=0.0)


def _violating_cases(rb, n=40, seed=6):
    """Hard states: large sideways accelerations, a COM near a tripod edge."""
    rng = np.random.default_rng(seed)
    feet = _stance_feet(rb)[None] + rng.normal(0, 0.01, (n, 6, 3))
    support = np.tile(np.array([1, 0, 1, 0, 1, 0], bool), (n, 1))
    support[n // 2:] = True
    acc = rng.normal(0, 3.0, (n, 3))
    acc[:, 2] = 0.0
    W = forces.body_wrench(rb.total_mass_kg, acc, gravity_mps2=G)
    W[:, 3:5] += rng.normal(0, 2.5, (n, 2))    # tipping moments
    return feet, support, W


@pytest.mark.parametrize("mu", [None, 0.4, 0.8])
def test_constrained_solution_keeps_limits_and_equilibrium(rb, mu):
    feet, support, W = _violating_cases(rb)
    d = forces.constrained_forces(feet, W, support, mu=mu)
    assert d.min_norm_violations.violated.sum() > 5        # the case exercises the solver
    assert np.array_equal(d.solved, d.min_norm_violations.violated)
    ok = d.feasible
    assert ok.sum() > 5
    C = forces.equilibrium_matrix(feet, support)
    resid = (C @ d.forces_N.reshape(len(W), -1, 1))[..., 0] - W
    assert np.abs(resid[ok]).max() < 1e-6
    v = forces.violations(d.forces_N[ok], support[ok], mu)
    assert v.normal_deficit_N.max() < 1e-6 and v.friction_excess_N.max() < 1e-6
    assert np.all(d.forces_N[ok][~support[ok]] == 0.0)
    # untouched where eq 20 was already inside the limits
    keep = ~d.solved
    np.testing.assert_array_equal(d.forces_N[keep], d.min_norm_N[keep])
    # the constrained optimum costs at least the unconstrained norm
    n_c = np.linalg.norm(d.forces_N[ok].reshape(ok.sum(), -1), axis=1)
    n_0 = np.linalg.norm(d.min_norm_N[ok].reshape(ok.sum(), -1), axis=1)
    assert np.all(n_c >= n_0 - 1e-9)


@pytest.mark.parametrize("mu", [None, 0.8])
def test_constrained_is_the_optimum_against_random_feasible_points(rb, mu):
    feet, support, W = _violating_cases(rb, n=6, seed=8)
    d = forces.constrained_forces(feet, W, support, mu=mu)
    rng = np.random.default_rng(9)
    C = forces.equilibrium_matrix(feet, support)
    checked = 0
    for i in np.flatnonzero(d.solved & d.feasible):
        # move along the null space of the support columns of C: every
        # feasible neighbour costs more
        cols = np.repeat(support[i], 3)
        _, _, Vt = np.linalg.svd(C[i][:, cols])
        null = Vt[6:]
        best = np.linalg.norm(d.forces_N[i])
        for _ in range(200):
            cand = np.zeros_like(d.forces_N[i])
            cand[support[i]] = (d.forces_N[i][support[i]].ravel()
                                + null.T @ rng.normal(0, 0.3, null.shape[0])).reshape(-1, 3)
            v = forces.violations(cand[None], support[i][None], mu)
            if not v.violated[0]:
                checked += 1
                assert np.linalg.norm(cand) >= best - 1e-6
    assert checked > 0


def test_infeasible_requests_are_flagged(rb):
    feet = _stance_feet(rb)
    W = forces.body_wrench(rb.total_mass_kg, [[20.0, 0.0, 0.0]], gravity_mps2=G)  # 2 g sideways push
    d = forces.constrained_forces(feet, W, mu=0.5)
    assert d.solved[0] and not d.feasible[0]
    assert np.all(np.isnan(d.forces_N[0]))


def test_violation_report_names_times_and_sizes(rb):
    feet, support, W = _violating_cases(rb)
    t = np.arange(len(W)) * 0.01
    f = forces.min_norm_forces(feet, W, support)
    v = forces.violations(f, support, 0.4)
    text = forces.violation_report(t, v, 0.4)
    assert f"{v.violated.sum()} of {len(W)} samples" in text
    assert f"worst {v.normal_deficit_N.max():.3f} N" in text
    runs = forces.violation_intervals(t, v.violated)
    assert sum(round((b - a) / 0.01) + 1 for a, b in runs) == v.violated.sum()


def test_stability_margin_of_the_tripod(rb):
    feet = _stance_feet(rb)
    tripod = np.array([1, 0, 1, 0, 1, 0], bool)
    m = forces.stability_margin(feet[None, :, :2], tripod[None])[0]
    # distance from the origin to the LF-LR edge and to the LR-RM / RM-LF edges
    p = feet[tripod][:, :2]
    def dist(a, b):
        d = b - a
        return abs(d[0] * a[1] - d[1] * a[0]) / np.hypot(*d)
    assert m == pytest.approx(min(dist(p[0], p[1]), dist(p[1], p[2]), dist(p[2], p[0])))
    outside = forces.stability_margin(feet[None, :, :2], tripod[None], com_xy_m=[[-0.2, 0.0]])[0]
    assert outside < 0
