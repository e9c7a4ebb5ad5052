"""The float64 reference kinematics (hexapod.kinematics) and the ik/fk CLI."""

import json

import numpy as np
import pytest

from hexapod import cli
from hexapod import kinematics as K


@pytest.fixture(scope="module")
def km():
    return K.Kinematics()


def random_joints(km, rng, n):
    lo, hi = km.limits_deg[:, 0], km.limits_deg[:, 1]
    return rng.uniform(lo, hi, (n, 3))


def test_fk_is_eq2_of_the_description(km):
    c, f, t = km.robot.link_lengths_mm
    np.testing.assert_allclose(km.fk([0.0, 0.0, 0.0]), [c + f + t, 0.0, 0.0], atol=1e-12)
    # Femur level, tibia straight down: foot at (coxa + femur, 0, -tibia).
    np.testing.assert_allclose(km.fk([0.0, 0.0, 90.0]), [c + f, 0.0, -t], atol=1e-12)
    # The coxa turns the whole leg about z.
    p = km.fk([30.0, 10.0, 40.0])
    q = km.fk([0.0, 10.0, 40.0])
    np.testing.assert_allclose(np.hypot(p[0], p[1]), q[0], atol=1e-12)
    np.testing.assert_allclose(np.degrees(np.arctan2(p[1], p[0])), 30.0, atol=1e-12)


def test_ik_inverts_fk_over_the_joint_space(km):
    rng = np.random.default_rng(1)
    q = random_joints(km, rng, 50000)
    p = km.fk(q)
    res = km.ik(p)
    # Feet folded behind the coxa axis would need t1 +/- 180 deg: the IK has only
    # the branch t1 = atan2(y, x), so they are a joint limit or out of reach.
    rho = km.coxa_mm + km.femur_mm * np.cos(np.radians(q[:, 1])) + km.tibia_mm * np.cos(np.radians(q[:, 1] - q[:, 2]))
    front = rho > 1e-6
    assert np.all(res.status[front] == K.OK)
    assert np.all(res.status[~front] != K.OK)
    np.testing.assert_allclose(res.angles_deg[front], q[front], atol=1e-6)
    np.testing.assert_allclose(km.fk(res.angles_deg[front]), p[front], atol=1e-9)


def test_ik_takes_the_knee_up_branch_and_the_sign_of_q1(km):
    # Below the coxa (z < 0) the femur still points up, the knee above the foot.
    res = km.ik([150.0, 0.0, -90.0])
    t1, t2, t3 = res.angles_deg
    assert res.status == K.OK and t1 == 0.0 and t2 > 0.0 and t3 > 0.0
    np.testing.assert_allclose(km.fk(res.angles_deg), [150.0, 0.0, -90.0], atol=1e-9)
    # Foot to the left of the leg axis: positive coxa angle.
    assert km.ik([150.0, 40.0, -90.0]).angles_deg[0] > 0.0


def test_classification(km):
    c, f, t = km.robot.link_lengths_mm
    st = km.ik(np.array([
        [c + f + t, 0.0, 0.0],                 # fully stretched: reachable
        [c + f + t + 0.5 * K.REACH_TOL_MM, 0, 0],  # within the slack: stretched
        [c + f + t + 1.0, 0.0, 0.0],           # beyond the reach
        [c + 10.0, 0.0, 0.0],                  # closer than |femur - tibia|
        [-100.0, 0.0, -60.0],                  # needs coxa 180 deg
        [c + 10.0, 0.0, 200.0],                # needs femur beyond +100
    ])).status
    assert st.tolist() == [K.OK, K.OK, K.OUT_OF_REACH, K.OUT_OF_REACH, K.JOINT_LIMIT, K.JOINT_LIMIT]
    r = km.ik([[c + f + t + 1.0, 0.0, 0.0], [-100.0, 0.0, -60.0]])
    assert np.all(np.isnan(r.angles_deg))
    assert km.ik([-100.0, 0.0, -60.0], check_limits=False).status == K.OK
    assert km.ik([np.nan, 0.0, 0.0]).status == K.OUT_OF_REACH


def test_mirror_symmetry(km):
    rng = np.random.default_rng(2)
    p = rng.uniform([40, -150, -200], [270, 150, 150], (20000, 3))
    a, b = km.ik(p), km.ik(p * [1, -1, 1])
    assert np.array_equal(a.status, b.status)
    ok = a.ok
    np.testing.assert_allclose(b.angles_deg[ok], a.angles_deg[ok] * [-1, 1, 1], atol=1e-9)


def test_body_transform_round_trip_and_stance(km):
    rng = np.random.default_rng(3)
    n = 2000
    legs = rng.integers(0, 6, n)
    foot = rng.uniform(-300, 300, (n, 3))
    t = rng.uniform(-40, 40, (n, 3))
    rpy = rng.uniform(-25, 25, (n, 3))
    leg_frame = km.body_to_leg(legs, foot, t, rpy)
    np.testing.assert_allclose(km.leg_to_body(legs, leg_frame, t, rpy), foot, atol=1e-9)
    # A translation or rotation of the body moves the feet the other way.
    np.testing.assert_allclose(km.body_to_leg(0, [10.0, 0, 0], [10.0, 0, 0]), km.body_to_leg(0, [0.0, 0, 0]), atol=1e-12)
    # Every stance foot is the same leg-frame point, in front of its own coxa.
    sw = km.stance_feet_world()
    assert np.all(sw[:, 2] == 0.0)
    h = km.stance_height_mm
    got = km.body_to_leg(np.arange(6), sw, [0.0, 0.0, h])
    np.testing.assert_allclose(got, np.broadcast_to(km.stance_foot_leg(), (6, 3)), atol=1e-9)
    # Left and right stance feet mirror each other (LF/RF, LM/RM, LR/RR).
    sb = km.stance_feet_body()
    np.testing.assert_allclose(sb[[5, 4, 3]], sb[[0, 1, 2]] * [1, -1, 1], atol=1e-9)
    with pytest.raises(ValueError):
        km.body_to_leg(6, [0.0, 0.0, 0.0])


def test_rotation_is_z_y_x(km):
    r = K.rotation(0.0, 0.0, 90.0)
    np.testing.assert_allclose(r @ [1.0, 0, 0], [0, 1.0, 0], atol=1e-12)
    r = K.rotation(90.0, 0.0, 0.0)
    np.testing.assert_allclose(r @ [0, 1.0, 0], [0, 0, 1.0], atol=1e-12)
    r = K.rotation(30.0, 20.0, 10.0)
    np.testing.assert_allclose(r, K.rotation(0, 0, 10.0) @ K.rotation(0, 20.0, 0) @ K.rotation(30.0, 0, 0), atol=1e-12)


def test_ticks_round_trip_and_limits(km):
    rng = np.random.default_rng(4)
    q = random_joints(km, rng, 5000)
    for leg in range(6):
        ticks, st = km.joints_to_ticks(leg, q)
        assert np.all(st == K.OK)
        back = km.ticks_to_joints(leg, ticks)
        assert np.all(np.abs(back - q) <= 0.5 * km.robot.deg_per_tick + 1e-9)
    centre = km.angle_at_centre_deg
    assert km.joints_to_ticks(0, centre)[0].tolist() == [512, 512, 512]
    # Mirrored legs turn their servos the other way.
    up = centre + [0.0, 10.0, 0.0]
    assert km.joints_to_ticks(0, up)[0][1] > 512 > km.joints_to_ticks(5, up)[0][1]
    over = centre + [km.limits_deg[0, 1] + 1.0, 0, 0]
    assert km.joints_to_ticks(0, over)[1] == K.JOINT_LIMIT


# ---- CLI ---------------------------------------------------------------------
def run_cli(capsys, *argv):
    rc = cli.main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_cli_ik_json_matches_the_reference(capsys, km):
    rc, out, _ = run_cli(capsys, "ik", "150", "20", "-90", "--json")
    assert rc == 0
    d = json.loads(out)
    assert d["ok"] is True and d["frame"] == "leg"
    np.testing.assert_allclose(d["angles_deg"], km.ik([150.0, 20.0, -90.0]).angles_deg, atol=1e-3)
    np.testing.assert_allclose(km.fk(d["angles_deg"]), [150.0, 20.0, -90.0], atol=1e-2)


def test_cli_ik_body_frame_with_leg(capsys, km):
    foot = km.stance_feet_body()[3]  # leg 4 (RR)
    rc, out, _ = run_cli(capsys, "ik", *map(str, foot), "--leg", "4", "--json")
    assert rc == 0
    d = json.loads(out)
    np.testing.assert_allclose(d["foot_leg_mm"], km.stance_foot_leg(), atol=1e-3)
    ticks, _ = km.joints_to_ticks(3, km.ik(km.stance_foot_leg()).angles_deg)
    assert d["ticks"] == ticks.tolist()


def test_cli_ik_unreachable_exits_nonzero_with_reason(capsys):
    rc, out, err = run_cli(capsys, "ik", "400", "0", "0")
    assert rc == 1 and "out of reach" in err and out == ""
    rc, out, _ = run_cli(capsys, "ik", "-100", "0", "-60", "--json")
    d = json.loads(out)
    assert rc == 1 and d["ok"] is False and d["status"] == "joint_limit" and "coxa" in d["reason"]
    rc, _, err = run_cli(capsys, "ik", "1", "2", "3", "--leg", "7")
    assert rc == 1 and "--leg" in err


def test_cli_fk(capsys, km):
    rc, out, _ = run_cli(capsys, "fk", "10", "20", "60", "--json")
    assert rc == 0
    np.testing.assert_allclose(json.loads(out)["foot_mm"], km.fk([10.0, 20.0, 60.0]), atol=1e-3)
    rc, out, _ = run_cli(capsys, "fk", "0", "0", "90", "--leg", "2")
    assert rc == 0 and "ticks coxa 512 femur 512 tibia 512" in out
    rc, _, err = run_cli(capsys, "fk", "0", "0", "200")
    assert rc == 1 and "tibia" in err
