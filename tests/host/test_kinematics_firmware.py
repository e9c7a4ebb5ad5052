"""The firmware's fixed-point kinematics (libhexcore.so through ctypes) against
the float64 reference, on the same rounded inputs.

Accuracy asked of the firmware (issue 3): angles within 0.05 deg, FK(IK(p))
within 0.3 mm, over >= 100,000 targets spread over the whole workspace and
1,000 random body poses. The only disagreements allowed in classification are
targets that sit, within the firmware's rounding, on a joint limit or on the
reach boundary's slack.
"""

import numpy as np
import pytest

from hexapod import corelib as CL
from hexapod import kinematics as K

ANGLE_TOL_DEG = 0.05
FKIK_TOL_MM = 0.3


@pytest.fixture(scope="module")
def ck():
    try:
        return CL.CoreKinematics()
    except CL.CoreLibraryMissing as e:
        pytest.skip(str(e))


@pytest.fixture(scope="module")
def km():
    return K.Kinematics()


def wrap_deg(d):
    return (np.asarray(d) + 180.0) % 360.0 - 180.0


def workspace_targets(km, rng, n):
    """n/2 from uniform joint angles (dense next to the stretched boundary) and
    n/2 uniform in the reachable volume (rejection from a box)."""
    lo, hi = km.limits_deg[:, 0], km.limits_deg[:, 1]
    a = km.fk(rng.uniform(lo, hi, (n, 3)))
    a = a[km.ik(a).ok][: n // 2]
    reach = km.coxa_mm + km.femur_mm + km.tibia_mm
    box = rng.uniform(-reach, reach, (4 * n, 3))
    b = box[km.ik(box).ok][: n - len(a)]
    return np.concatenate([a, b])


def boundary_slack_mm2(km, p_mm):
    """How far inside the slack band of the outer reach test a target is (mm^2)."""
    r = np.hypot(p_mm[..., 0], p_mm[..., 1]) - km.coxa_mm
    outer = km.femur_mm + km.tibia_mm
    return outer**2 - (r * r + p_mm[..., 2] ** 2) + 2.0 * outer * K.REACH_TOL_MM


def limit_margin_deg(km, angles_deg):
    return np.min(np.minimum(angles_deg - km.limits_deg[:, 0], km.limits_deg[:, 1] - angles_deg), axis=-1)


def check_agreement(km, p_mm, q_bam, st_fw, ref):
    """Shared assertions: classification, angles, FK(IK)."""
    disagree = st_fw != ref.status
    # Explain every disagreement: on a joint limit or on the reach slack.
    relaxed = km.ik(p_mm[disagree], check_limits=False)
    near_limit = np.abs(limit_margin_deg(km, relaxed.angles_deg)) < ANGLE_TOL_DEG
    near_reach = np.abs(boundary_slack_mm2(km, p_mm[disagree])) < 0.1
    unexplained = ~(near_limit | near_reach)
    assert not unexplained.any(), p_mm[disagree][unexplained][:5]
    assert disagree.mean() < 1e-3
    both = (st_fw == K.OK) & ref.ok
    fw_deg = CL.bam_to_deg(q_bam[both])
    err = np.abs(wrap_deg(fw_deg - ref.angles_deg[both]))
    assert err.max() <= ANGLE_TOL_DEG, (err.max(axis=0), p_mm[both][np.argmax(err.max(axis=1))])
    fkik = np.linalg.norm(km.fk(fw_deg) - p_mm[both], axis=-1)
    assert fkik.max() <= FKIK_TOL_MM
    return both, err, fkik


def test_reach_slack_matches_the_firmware(ck):
    assert ck.reach_tol_mm == K.REACH_TOL_MM


def test_ik_over_100k_targets_in_the_whole_workspace(ck, km):
    rng = np.random.default_rng(20261214)
    p = workspace_targets(km, rng, 120_000)
    assert len(p) == 120_000
    q4 = CL.mm_to_q4(p)
    p_mm = CL.q4_to_mm(q4)  # the reference sees exactly what the firmware sees
    q_bam, st = ck.ik_q4(q4)
    ref = km.ik(p_mm)
    both, err, fkik = check_agreement(km, p_mm, q_bam, st, ref)
    assert both.sum() >= 100_000
    # The workspace really is covered: every joint over most of its range.
    lo, hi = km.limits_deg[:, 0], km.limits_deg[:, 1]
    span = np.ptp(ref.angles_deg[both], axis=0)
    assert np.all(span > 0.9 * (hi - lo))


def test_firmware_fk_matches_eq2(ck, km):
    rng = np.random.default_rng(5)
    lo, hi = km.limits_deg[:, 0], km.limits_deg[:, 1]
    q_bam = CL.deg_to_bam(rng.uniform(lo, hi, (50_000, 3)))
    fw = CL.q4_to_mm(ck.fk_bam(q_bam))
    ref = km.fk(CL.bam_to_deg(q_bam))
    assert np.abs(fw - ref).max() <= 0.1


def test_1000_body_poses(ck, km):
    rng = np.random.default_rng(7)
    n = 1200
    rpy_bam = CL.deg_to_bam(rng.uniform([-10, -10, -15], [10, 10, 15], (n, 3)))
    t_q4 = CL.mm_to_q4(rng.uniform([-25, -25, 70], [25, 25, 110], (n, 3)))
    feet = km.stance_feet_world()[None, :, :] + rng.uniform([-25, -25, 0], [25, 25, 25], (n, 6, 3))
    feet_q4 = CL.mm_to_q4(feet)
    q_fw = np.zeros((n, 6, 3), dtype=np.int16)
    st_fw = np.zeros(n, dtype=int)
    bad_fw = np.zeros(n, dtype=int)
    for i in range(n):
        pose = ck.pose(t_q4[i], *rpy_bam[i])
        st_fw[i], q_fw[i], bad_fw[i] = ck.frame_joints(pose, feet_q4[i])
    # The reference on the same rounded pose and feet.
    legs = np.broadcast_to(np.arange(6), (n, 6))
    foot_leg = km.body_to_leg(legs, CL.q4_to_mm(feet_q4), CL.q4_to_mm(t_q4)[:, None, :],
                              CL.bam_to_deg(rpy_bam)[:, None, :])
    ref = km.ik(foot_leg)
    frame_ok = np.all(ref.ok, axis=1)
    assert frame_ok.sum() >= 1000  # at least 1000 feasible poses compared ...
    assert (~frame_ok).any()       # ... and some infeasible ones
    # Whole frames: the firmware fails exactly where the reference has a bad leg
    # (the first one), except on the rounding edge of a limit or the reach.
    agree = (st_fw == K.OK) == frame_ok
    assert agree.mean() > 0.995
    first_bad = np.argmax(~ref.ok, axis=1)
    fails = (st_fw != K.OK) & ~frame_ok
    assert np.all(bad_fw[fails] == first_bad[fails])
    good = (st_fw == K.OK) & frame_ok
    err = np.abs(wrap_deg(CL.bam_to_deg(q_fw[good]) - ref.angles_deg[good]))
    assert err.max() <= ANGLE_TOL_DEG
    fkik = np.linalg.norm(km.fk(CL.bam_to_deg(q_fw[good])) - foot_leg[good], axis=-1)
    assert fkik.max() <= FKIK_TOL_MM


def test_body_to_leg_accuracy(ck, km):
    rng = np.random.default_rng(8)
    worst = 0.0
    for _ in range(200):
        rpy = CL.deg_to_bam(rng.uniform(-20, 20, 3))
        t = CL.mm_to_q4(rng.uniform([-30, -30, 60], [30, 30, 120]))
        pose = ck.pose(t, *rpy)
        legs = rng.integers(0, 6, 100)
        f = CL.mm_to_q4(rng.uniform(-200, 200, (100, 3)))
        out, st = ck.body_to_leg_q4(pose, legs, f)
        assert np.all(st == K.OK)
        ref = km.body_to_leg(legs, CL.q4_to_mm(f), CL.q4_to_mm(t), CL.bam_to_deg(rpy))
        worst = max(worst, np.abs(CL.q4_to_mm(out) - ref).max())
    assert worst <= 0.1


def test_frame_ticks_follow_the_reference_mapping(ck, km):
    rng = np.random.default_rng(9)
    checked = 0
    for _ in range(200):
        rpy = CL.deg_to_bam(rng.uniform(-10, 10, 3))
        t = CL.mm_to_q4([0.0, 0.0, km.stance_height_mm])
        feet = CL.mm_to_q4(km.stance_feet_world() + rng.uniform([-20, -20, 0], [20, 20, 20], (6, 3)))
        pose = ck.pose(t, *rpy)
        st, ticks, _ = ck.frame(pose, feet)
        st_q, q, _ = ck.frame_joints(pose, feet)
        assert st == st_q
        if st != K.OK:
            assert np.all(ticks == 0xFFFF)
            continue
        checked += 1
        exact = km.joints_to_ticks_exact(np.arange(6), CL.bam_to_deg(q)).reshape(-1)
        assert np.abs(ticks.astype(float) - exact).max() <= 0.51
    assert checked > 150


def test_edge_cases_against_the_reference(ck, km):
    c, f, t = km.robot.link_lengths_mm
    # Exactly on the outer boundary in many directions (then rounded to Q4).
    a = np.radians(np.linspace(-85, 85, 341))
    yaw = np.radians(np.linspace(-70, 70, 341))
    rho = c + (f + t) * np.cos(a)
    on = np.stack([rho * np.cos(yaw), rho * np.sin(yaw), (f + t) * np.sin(a)], axis=-1)
    cases = {
        "stretched": np.array([[c + f + t, 0.0, 0.0]]),
        "under_coxa": np.array([[0.0, 0.0, -z] for z in np.linspace(60.0, 210.0, 31)]),
        "boundary": on,
    }
    for name, pts in cases.items():
        q4 = CL.mm_to_q4(pts)
        p_mm = CL.q4_to_mm(q4)
        q_bam, st = ck.ik_q4(q4)
        ref = km.ik(p_mm)
        both, _, _ = check_agreement(km, p_mm, q_bam, st, ref)
        assert both.any(), name
    q_bam, st = ck.ik_q4(CL.mm_to_q4([[c + f + t, 0.0, 0.0]]))
    assert st[0] == K.OK and q_bam[0].tolist() == [0, 0, 0]


def test_mirror_symmetry(ck):
    rng = np.random.default_rng(10)
    q4 = CL.mm_to_q4(rng.uniform([40, -150, -200], [270, 150, 150], (50_000, 3)))
    a, sa = ck.ik_q4(q4)
    b, sb = ck.ik_q4(q4 * np.array([1, -1, 1], dtype=np.int16))
    assert np.array_equal(sa, sb)
    ok = sa == K.OK
    assert ok.sum() > 10_000
    assert np.abs(a[ok, 0].astype(int) + b[ok, 0]).max() <= 1
    assert np.array_equal(a[ok, 1:], b[ok, 1:])


def test_every_error_class_writes_nothing(ck, km):
    c, f, t = km.robot.link_lengths_mm
    targets = CL.mm_to_q4([[c + f + t + 1.0, 0, 0], [c + 10.0, 0, 0], [-100.0, 0, -60.0], [c + 10.0, 0, 200.0]])
    q = np.full((4, 3), 777, dtype=np.int16)
    st = np.zeros(4, dtype=np.uint8)
    ck.lib.kin_batch_ik(np.ascontiguousarray(targets), 4, q, st)
    assert st.tolist() == [K.OUT_OF_REACH, K.OUT_OF_REACH, K.JOINT_LIMIT, K.JOINT_LIMIT]
    assert np.all(q == 777)
    pose = ck.pose(CL.mm_to_q4([0, 0, km.stance_height_mm]))
    feet = CL.mm_to_q4(km.stance_feet_world())
    feet[2] = CL.mm_to_q4([-400.0, 300.0, 0.0])
    st, ticks, bad = ck.frame(pose, feet)
    assert st == K.OUT_OF_REACH and bad == 2 and np.all(ticks == 0xFFFF)
    st, ticks = ck.joints_to_ticks(9, [0, 0, 0])
    assert st == CL.KIN_BAD_ARG and np.all(ticks == 0xFFFF)
    st, ticks = ck.joints_to_ticks(0, CL.deg_to_bam([80.0, 0.0, 90.0]))
    assert st == K.JOINT_LIMIT and np.all(ticks == 0xFFFF)
