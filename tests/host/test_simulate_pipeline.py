"""The dynamics pipeline on hand-made joint trajectories (no gait needed)."""

import numpy as np
import pytest

from hexapod import dynamics, kinematics, robot, simulate


@pytest.fixture(scope="module")
def rb():
    return robot.load()


def _stance(n=50, t2=0.3, t3=1.6):
    q = np.zeros((n, 6, 3))
    q[..., 1], q[..., 2] = t2, t3
    return q, np.zeros_like(q), np.zeros_like(q)


def test_standing_pipeline_carries_the_weight_with_gravity_and_foot_torques(rb):
    q, qd, qdd = _stance()
    sup = np.ones((len(q), 6), bool)
    a = simulate.analyse(rb, np.arange(len(q)) * 0.01, q, qd, qdd, sup, mu=0.5)
    Mg = rb.total_mass_kg * rb.raw["robot"]["gravity_mps2"]
    np.testing.assert_allclose(a.min_norm_N[..., 2].sum(axis=1), Mg, rtol=1e-12)
    assert not a.qp_solved.any()
    model = dynamics.leg_model(rb)
    for leg in rb.legs:
        F_leg = dynamics.body_to_leg(leg, a.min_norm_N[:, leg.index])
        J = dynamics.foot_jacobian(model, q[:, leg.index])
        expect = dynamics.gravity_torques(model, q[:, leg.index]) - np.einsum("nji,nj->ni", J, F_leg)
        np.testing.assert_allclose(a.tau_Nm[:, leg.index], expect, atol=1e-12)
    # a supporting femur pushes the foot down: its torque is negative
    assert np.all(a.tau_Nm[:, :, 1] < 0)
    # feet by FK at the mounts: LF mirrors RF
    np.testing.assert_allclose(a.feet_body_m[:, 0] * [1, -1, 1], a.feet_body_m[:, 5], atol=1e-12)
    assert np.all(a.margin_m > 0)


def test_swing_legs_only_hold_themselves(rb):
    q, qd, qdd = _stance(10)
    sup = np.tile(np.array([1, 0, 1, 0, 1, 0], bool), (10, 1))
    a = simulate.analyse(rb, np.arange(10) * 0.01, q, qd, qdd, sup)
    assert np.all(a.min_norm_N[:, ~sup[0]] == 0.0)
    model = dynamics.leg_model(rb)
    np.testing.assert_allclose(a.tau_Nm[:, 1], dynamics.gravity_torques(model, q[:, 1]), atol=1e-12)


def test_body_acceleration_shifts_the_feet_forces(rb):
    q, qd, qdd = _stance(5)
    sup = np.ones((5, 6), bool)
    acc = np.array([0.8, 0.0, 0.0])
    a = simulate.analyse(rb, np.arange(5) * 0.01, q, qd, qdd, sup, body_acc_mps2=acc)
    np.testing.assert_allclose(a.min_norm_N[..., 0].sum(axis=1), rb.total_mass_kg * 0.8, rtol=1e-12)
    # accelerating forward with the feet below the COM shifts load to the rear
    # feet: sum(x fz) = sum(z fx) = -h M a < 0
    assert np.all(a.min_norm_N[:, 2, 2] > a.min_norm_N[:, 0, 2])
    x, z = a.feet_body_m[..., 0], a.feet_body_m[..., 2]
    np.testing.assert_allclose((x * a.min_norm_N[..., 2]).sum(axis=1), (z * a.min_norm_N[..., 0]).sum(axis=1),
                               atol=1e-12)


def test_moving_joints_change_the_torques_by_m_qdd_plus_v(rb):
    rng = np.random.default_rng(3)
    q, _, _ = _stance(20)
    q = q + rng.normal(0, 0.05, q.shape)
    qd, qdd = rng.normal(0, 2, q.shape), rng.normal(0, 20, q.shape)
    sup = np.ones((20, 6), bool)
    still = simulate.analyse(rb, np.arange(20) * 0.01, q, 0 * qd, 0 * qdd, sup)
    moving = simulate.analyse(rb, np.arange(20) * 0.01, q, qd, qdd, sup)
    model = dynamics.leg_model(rb)
    for leg in range(6):
        M = dynamics.mass_matrix(model, q[:, leg])
        V = dynamics.coriolis_centrifugal(model, q[:, leg], qd[:, leg])
        np.testing.assert_allclose(moving.tau_Nm[:, leg] - still.tau_Nm[:, leg],
                                   np.einsum("nij,nj->ni", M, qdd[:, leg]) + V, atol=1e-12)


def test_csv_has_every_column_and_plots_are_written(rb, tmp_path):
    q, qd, qdd = _stance(30)
    sup = np.ones((30, 6), bool)
    sup[10:20, [1, 3, 5]] = False
    a = simulate.analyse(rb, np.arange(30) * 0.02, q, qd, qdd, sup, mu=0.5)
    out = tmp_path / "sim.csv"
    simulate.write_csv(a, rb, out, ["made by a test"])
    lines = out.read_text().splitlines()
    assert lines[0] == "# made by a test"
    header = lines[1].split(",")
    assert header == simulate.csv_columns(rb) and len(set(header)) == len(header)
    data = np.loadtxt(out, delimiter=",", comments="#", skiprows=2)
    assert data.shape == (30, len(header))
    np.testing.assert_allclose(data[:, header.index("leg3_fz_N")], a.min_norm_N[:, 2, 2], rtol=1e-5)
    np.testing.assert_array_equal(data[:, header.index("leg2_support")], sup[:, 1])
    np.testing.assert_allclose(data[:, header.index("leg1_femur_deg")], np.degrees(q[:, 0, 1]), rtol=1e-5)
    paths = simulate.plot_all(a, rb, tmp_path / "fig")
    names = sorted(p.name for p in paths)
    for stem in ("foot_forces", "joint_torques", "foot_trajectories"):
        assert f"{stem}.png" in names and f"{stem}.svg" in names
    assert all(p.stat().st_size > 1000 for p in paths)


def test_bad_pipeline_input_is_refused(rb):
    q, qd, qdd = _stance(4)
    with pytest.raises(ValueError, match="joint arrays"):
        simulate.analyse(rb, np.arange(4), q[:, :5], qd, qdd, np.ones((4, 6), bool))
    with pytest.raises(ValueError, match="support must be"):
        simulate.analyse(rb, np.arange(4), q, qd, qdd, np.ones((4, 5), bool))
    with pytest.raises(ValueError, match="one time per sample"):
        simulate.analyse(rb, np.arange(3), q, qd, qdd, np.ones((4, 6), bool))
    sup = np.zeros((4, 6), bool)
    sup[:, :2] = True
    with pytest.raises(ValueError, match="3 to 6"):
        simulate.analyse(rb, np.arange(4), q, qd, qdd, sup)


def test_gait_parameters_are_checked(rb):
    p = simulate.GaitParams.from_robot(rb)
    assert p.period_s == rb.raw["gait"]["period_s"] and p.mu == rb.raw["contact"]["foot_friction_mu"]
    assert simulate.GaitParams.from_robot(rb, period_s=3.0).period_s == 3.0
    for bad, msg in (({"gait": "gallop"}, "choose one"), ({"period_s": 0.0}, "positive"),
                     ({"cycles": 0}, "cycles"), ({"speed": 1}, "unknown")):
        with pytest.raises(ValueError, match=msg):
            simulate.GaitParams.from_robot(rb, **bad)


def test_feet_agree_with_the_dynamics_leg_model(rb):
    """Body-frame feet, taken back into each leg frame, are the D-H model's foot."""
    k = kinematics.Kinematics(rb)
    model = dynamics.leg_model(rb)
    rng = np.random.default_rng(11)
    q_deg = np.column_stack((rng.uniform(-60, 60, 40), rng.uniform(-60, 60, 40), rng.uniform(10, 150, 40)))
    q = np.radians(np.repeat(q_deg[:, None, :], 6, axis=1))
    feet = simulate.feet_in_body(rb, q)
    assert feet.shape == (40, 6, 3)
    for leg in range(6):
        np.testing.assert_allclose(k.body_to_leg(leg, feet[:, leg] * 1000.0) / 1000.0,
                                   dynamics.foot_position(model, q[:, leg]), atol=1e-12)
