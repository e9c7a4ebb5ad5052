"""Newton-Euler leg dynamics against hand statics and an independent Lagrangian."""

import numpy as np
import pytest

from hexapod import dynamics, robot


@pytest.fixture(scope="module")
def model():
    return dynamics.leg_model()


def _hand_gravity(rb, q):
    """Gravity torques by moments of the link weights about the joint axes."""
    g = rb.raw["robot"]["gravity_mps2"]
    m = rb.raw["mass"]
    _, lf, lt = (v / 1000.0 for v in rb.link_lengths_mm)
    m2, m3 = m["femur_kg"], m["tibia_kg"]
    c2, c23 = np.cos(q[:, 1]), np.cos(q[:, 1] - q[:, 2])
    arm_tibia = lt * m["tibia_com_frac"] * c23
    tau2 = g * (m2 * m["femur_com_frac"] * lf * c2 + m3 * (lf * c2 + arm_tibia))
    tau3 = -g * m3 * arm_tibia          # positive t3 pitches the tibia down
    return np.stack((np.zeros_like(tau2), tau2, tau3), axis=1)


def test_single_leg_gravity_matches_hand_derivation(model):
    rb = robot.load()
    rng = np.random.default_rng(1)
    q = np.radians(np.column_stack((rng.uniform(-75, 75, 50), rng.uniform(-90, 90, 50), rng.uniform(0, 150, 50))))
    np.testing.assert_allclose(dynamics.gravity_torques(model, q), _hand_gravity(rb, q), atol=1e-12)
    # the stretched horizontal leg, by the numbers
    tau = dynamics.gravity_torques(model, np.zeros(3))
    assert tau[1] == pytest.approx(9.81 * (0.075 * 0.041 + 0.030 * (0.082 + 0.056)))
    assert tau[2] == pytest.approx(-9.81 * 0.030 * 0.056)


def test_gravity_follows_the_description(tmp_path):
    src = robot.default_path().read_text()
    p = tmp_path / "robot.toml"
    p.write_text(src.replace("tibia_kg = 0.030", "tibia_kg = 0.060"))
    rb = robot.load(p)
    q = np.radians([[10.0, 20.0, 80.0]])
    np.testing.assert_allclose(dynamics.gravity_torques(dynamics.leg_model(rb), q), _hand_gravity(rb, q), atol=1e-12)


def test_foot_jacobian_is_the_derivative_of_eq2(model):
    rng = np.random.default_rng(2)
    q = rng.uniform(-1.5, 1.5, (20, 3))
    h = 1e-6
    J = dynamics.foot_jacobian(model, q)
    for j in range(3):
        dq = np.zeros(3)
        dq[j] = h
        num = (dynamics.foot_position(model, q + dq) - dynamics.foot_position(model, q - dq)) / (2 * h)
        np.testing.assert_allclose(J[:, :, j], num, atol=1e-8)
    # eq 2 with the paper's numbers: stretched leg reaches 52 + 82 + 140 mm
    np.testing.assert_allclose(dynamics.foot_position(model, np.zeros(3)), [0.274, 0.0, 0.0])


def _link_poses(model, q):
    """Rotation of each link frame and its COM in {0}, straight from the D-H chain."""
    R = dynamics.link_rotations(model, q[None])[0]
    T = np.eye(3)
    p = np.zeros(3)
    out = []
    for i in range(3):
        p = p + T @ np.array([model.a_m[i], 0.0, 0.0])
        T = T @ R[i]
        out.append((T.copy(), p + T @ model.com_m[i]))
    return out


def test_dh_chain_reaches_the_eq2_foot(model):
    """The chain the energy is built on is eq 1's product, which must give eq 2."""
    rng = np.random.default_rng(7)
    for q in rng.uniform(-1.5, 1.5, (10, 3)):
        R_tibia, com_tibia = _link_poses(model, q)[2]
        foot = com_tibia + R_tibia @ np.array([model.a_m[3] - model.com_m[2, 0], 0.0, 0.0])
        np.testing.assert_allclose(foot, dynamics.foot_position(model, q), atol=1e-12)


def _kinetic(model, q, qd, h=1e-6):
    """Kinetic energy with velocities from finite differences of the poses."""
    plus, minus = _link_poses(model, q + h * qd), _link_poses(model, q - h * qd)
    now = _link_poses(model, q)
    T = 0.0
    for i, ((Rp, cp), (Rm, cm), (R0, _)) in enumerate(zip(plus, minus, now)):
        v = (cp - cm) / (2 * h)
        W = (Rp - Rm) / (2 * h) @ R0.T          # skew(omega) in {0}
        w = np.array([W[2, 1], W[0, 2], W[1, 0]])
        I0 = R0 @ model.inertia_kgm2[i] @ R0.T
        T += 0.5 * model.mass_kg[i] * v @ v + 0.5 * w @ I0 @ w
    return T


def _potential(model, q):
    return sum(model.mass_kg[i] * model.gravity_mps2 * c[2] for i, (_, c) in enumerate(_link_poses(model, q)))


def _lagrange_mass(model, q):
    e = np.eye(3)
    M = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            M[i, j] = _kinetic(model, q, e[i] + e[j]) - _kinetic(model, q, e[i]) - _kinetic(model, q, e[j])
    return M


def _lagrange_torque(model, q, qd, qdd, h=1e-5):
    """tau = M qdd + (dM/dt) qd - dT/dq + dU/dq, every derivative numerical."""
    M = _lagrange_mass(model, q)
    e = np.eye(3)
    dM = [(_lagrange_mass(model, q + h * e[k]) - _lagrange_mass(model, q - h * e[k])) / (2 * h) for k in range(3)]
    Mdot = sum(dM[k] * qd[k] for k in range(3))
    dT = np.array([0.5 * qd @ dM[k] @ qd for k in range(3)])
    dU = np.array([(_potential(model, q + h * e[k]) - _potential(model, q - h * e[k])) / (2 * h) for k in range(3)])
    return M @ qdd + Mdot @ qd - dT + dU, M


def test_newton_euler_equals_lagrangian_on_random_states(model):
    rng = np.random.default_rng(3)
    for _ in range(8):
        q = rng.uniform(-1.5, 1.5, 3)
        qd = rng.uniform(-6, 6, 3)
        qdd = rng.uniform(-60, 60, 3)
        tau_l, M_l = _lagrange_torque(model, q, qd, qdd)
        tau_ne = dynamics.inverse_dynamics(model, q, qd, qdd)
        np.testing.assert_allclose(tau_ne, tau_l, atol=2e-6 * (1 + np.abs(tau_l).max()))
        np.testing.assert_allclose(dynamics.mass_matrix(model, q), M_l, atol=1e-8)


def test_eq16_terms_add_up_to_one_pass(model):
    rng = np.random.default_rng(4)
    n = 200
    q, qd, qdd = rng.uniform(-1.5, 1.5, (n, 3)), rng.uniform(-5, 5, (n, 3)), rng.uniform(-50, 50, (n, 3))
    F = rng.uniform(-5, 5, (n, 3))
    M = dynamics.mass_matrix(model, q)
    assert np.allclose(M, np.swapaxes(M, 1, 2)) and np.all(np.linalg.eigvalsh(M) > 0)
    J = dynamics.foot_jacobian(model, q)
    composed = (np.einsum("nij,nj->ni", M, qdd) + dynamics.coriolis_centrifugal(model, q, qd)
                + dynamics.gravity_torques(model, q) - np.einsum("nji,nj->ni", J, F))
    np.testing.assert_allclose(dynamics.joint_torques(model, q, qd, qdd, F), composed, atol=1e-12)


def test_base_acceleration_acts_like_gravity(model):
    q = np.radians([[15.0, 25.0, 70.0]])
    zero = np.zeros_like(q)
    # accelerating the mount upward at g adds one more gravity
    up = dynamics.inverse_dynamics(model, q, zero, zero, base_acc_mps2=[0.0, 0.0, model.gravity_mps2])
    np.testing.assert_allclose(up, 2 * dynamics.gravity_torques(model, q), atol=1e-12)
    # a body turning about z at a constant rate: same as spinning the coxa joint
    w = 2.0
    spun = dynamics.inverse_dynamics(model, q, zero, zero, base_omega_rad_s=[0.0, 0.0, w], gravity=False)
    joint = dynamics.inverse_dynamics(model, q, [[w, 0.0, 0.0]], zero, gravity=False)
    np.testing.assert_allclose(spun, joint, atol=1e-12)


def test_bad_shapes_are_refused(model):
    with pytest.raises(ValueError, match="3 entries"):
        dynamics.inverse_dynamics(model, np.zeros((4, 2)), np.zeros((4, 2)), np.zeros((4, 2)))
    with pytest.raises(ValueError, match="shapes differ"):
        dynamics.inverse_dynamics(model, np.zeros((4, 3)), np.zeros((5, 3)), np.zeros((4, 3)))
