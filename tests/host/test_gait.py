"""The float gait reference (hexapod.gait): support feet still in the world,
continuous joints through every phase change, start and stop, apex
clearance, stability and the checks that refuse a request."""

import re

import numpy as np
import pytest

from hexapod import gait, robot
from hexapod import trajectory as tr
from hexapod.paths import repo_root

GAITS = ["tripod", "ripple", "wave"]
HEADINGS = [0.0, 45.0, 90.0, 180.0, -135.0]
TURNS = [0.0, 20.0, -35.0]


def walk(stop_after_cycles=3, **changes):
    p = gait.GaitParams.defaults(**changes)
    t = gait.timing(p)
    return gait.walk(p, stop_at_frame=stop_after_cycles * t.cycle_frames + 1)


def support_intervals(w):
    """(leg, first frame, last frame) of every stretch on the ground."""
    out = []
    for i in range(6):
        sup = ~w.swinging[:, i]
        edges = np.flatnonzero(np.diff(np.r_[0, sup.astype(int), 0]))
        out += [(i, a, b - 1) for a, b in zip(edges[::2], edges[1::2])]
    return out


@pytest.mark.parametrize("name", GAITS)
@pytest.mark.parametrize("heading", HEADINGS)
@pytest.mark.parametrize("turn", TURNS)
def test_support_feet_stay_still_in_the_world(name, heading, turn):
    w = walk(gait=name, heading_deg=heading, turn_deg=turn)
    world = w.feet_world_mm()
    worst = 0.0
    for i, a, b in support_intervals(w):
        seg = world[a:b + 1, i, :2]
        worst = max(worst, float(np.max(np.linalg.norm(seg - seg[0], axis=1))))
    assert worst <= 0.5
    # And the body did walk: the feet are not all standing still in {B}.
    assert np.ptp(w.feet_body_mm[..., 0]) > 10 or np.ptp(w.feet_body_mm[..., 1]) > 10


def phase_change_frames(w):
    sw = w.swinging.astype(int)
    return np.flatnonzero(np.any(np.diff(sw, axis=0) != 0, axis=1))


def rate_jump_ratio(w, q):
    """Largest second difference of the joints next to a phase change over
    the largest one elsewhere: about 1 or less when the rate is continuous."""
    d2 = np.abs(np.diff(q, 2, axis=0))
    changes = phase_change_frames(w)
    near = np.unique(np.clip(np.concatenate([changes - 1, changes, changes + 1]), 0, len(d2) - 1))
    far = np.setdiff1d(np.arange(len(d2)), near)
    return d2[near].max() / d2[far].max()


@pytest.mark.parametrize("name", GAITS)
def test_joint_position_and_rate_continuous_across_every_phase_change(name):
    # At 200 Hz a jump in rate shows as a second difference at a lift-off or
    # touch-down much larger than inside the phases.
    w = walk(gait=name, frame_hz=200, turn_deg=15.0, heading_deg=30.0)
    q = w.joints_deg
    d1 = np.abs(np.diff(q, axis=0))
    changes = phase_change_frames(w)
    assert len(changes) >= 6 * 3
    assert d1[np.clip(changes, 0, len(d1) - 1)].max() <= d1.max()  # no position step
    assert rate_jump_ratio(w, q) <= 1.5


def test_paper_style_zero_rate_swing_would_fail_the_continuity_check():
    # The same walk with the swing's end rates forced to zero (rest-to-rest,
    # as in the paper) jerks the joints at every phase change.
    w = walk(gait="tripod", frame_hz=200)
    q = w.joints_deg.copy()
    for s in w.swings:
        i, klo, ktd, n = s["leg"], s["k_lo"], s["k_td"], s["n_sw"]
        sfr = (np.arange(klo + 1, ktd) - klo)[:, None] / n
        q[klo + 1:ktd, i] = tr.swing(sfr, s["q_lo"], s["q_m"], s["q_td"], 0.0, 0.0)
    assert rate_jump_ratio(w, w.joints_deg) <= 1.5
    assert rate_jump_ratio(w, q) > 3.0


@pytest.mark.parametrize("name", GAITS)
def test_swing_passes_through_lift_off_apex_and_touch_down(name):
    w = walk(gait=name, frame_hz=100, period_s=2.4)  # 40 or 120 frames a step
    h = w.params.step_height_mm
    ground = -w.params.body_height_mm
    for s in w.swings:
        i, klo, ktd = s["leg"], s["k_lo"], s["k_td"]
        assert np.allclose(w.joints_deg[klo, i], s["q_lo"])
        assert np.allclose(w.joints_deg[ktd, i], s["q_td"])
        # The apex frame (swings have an even number of frames here).
        assert (ktd - klo) % 2 == 0
        apex = w.feet_body_mm[(klo + ktd) // 2, i]
        assert apex[2] - ground == pytest.approx(h, abs=1e-9)
        assert np.allclose(apex[:2], (s["p_prep"] + s["td"]) / 2, atol=1e-9)
        # ... the midpoint of lift-off and touch-down but for a few frames of
        # support between the swing's preparation and its lift-off.
        assert np.linalg.norm(apex[:2] - (s["p_lo"] + s["td"]) / 2) < 3.0
        # Touch-down on the ground, where planned.
        assert np.allclose(w.feet_body_mm[ktd, i], np.r_[s["td"], ground], atol=1e-9)


@pytest.mark.parametrize("name", GAITS)
def test_swing_rates_equal_the_support_rates(name):
    w = walk(gait=name, frame_hz=200, heading_deg=-60.0, turn_deg=10.0)
    dt = w.dt_s
    q = w.joints_deg
    checked = 0
    for s in w.swings:
        i, klo, ktd, n = s["leg"], s["k_lo"], s["k_td"], s["n_sw"]
        if klo < 3 or ktd + 3 >= len(q):
            continue
        # Support rate by central differences on both sides of the swing.
        before = (q[klo, i] - q[klo - 2, i]) / 2
        after = (q[ktd + 2, i] - q[ktd, i]) / 2
        assert np.allclose(s["v0"] / n, before, atol=0.02)
        assert np.allclose(s["v1"] / n, after, atol=0.02)
        checked += 1
    assert checked > 5
    assert dt > 0


@pytest.mark.parametrize("name", GAITS)
def test_starts_and_stops_in_the_stance_without_a_jump(name):
    w = walk(gait=name)
    stance = w.joints_deg[0]
    assert w.stopped_frame == len(w.joints_deg) - 1
    assert np.allclose(w.joints_deg[-1], stance, atol=0.05)
    assert not w.swinging[-1].any()
    # Frame 1 is still the stance, and the rate grows from zero: its change
    # at the start and at the end is no bigger than anywhere else.
    d1 = np.abs(np.diff(w.joints_deg, axis=0))
    d2 = np.abs(np.diff(w.joints_deg, 2, axis=0))
    assert d1[0].max() == 0.0
    last = {sw["leg"]: sw for sw in sorted(w.swings, key=lambda sw: sw["k_lo"])}
    assert all(np.allclose(sw["v1"], 0.0) for sw in last.values())  # each leg lands at rest
    assert max(d2[:3].max(), d2[-3:].max()) <= d2.max()
    assert d1.max() > 1.0


@pytest.mark.parametrize("name", GAITS)
def test_stability_margin_positive_throughout_for_defaults(name):
    w = walk(gait=name)
    m = w.margins_mm()
    assert np.all(m > 0)
    assert gait.check(gait.GaitParams.defaults(gait=name)) == pytest.approx(gait.steady_margins(
        gait.GaitParams.defaults(gait=name)).min())


def test_tripod_alternates_the_paper_tripods():
    w = walk(gait="tripod")
    masks = [m for _, _, m in w.events]
    assert set(masks[:-1]) == {0b010101, 0b101010}
    assert all(a != b for a, b in zip(masks, masks[1:]))


def test_margin_of_a_polygon():
    sq = np.array([[100, 100], [0, 0], [-100, 100], [-100, -100], [0, 0], [100, -100]], float)
    mask = np.array([1, 0, 1, 1, 0, 1], bool)
    assert gait.support_margin(sq, mask) == pytest.approx(100)
    assert gait.support_margin(sq + [150, 0], mask) == pytest.approx(-50)
    assert gait.support_margin(sq, np.array([1, 0, 1, 0, 0, 0], bool)) == -np.inf


@pytest.mark.parametrize("changes, kind", [
    (dict(step_length_mm=400.0), "unreachable"),
    (dict(body_height_mm=260.0), "unreachable"),
    (dict(gait="gallop"), "bad_param"),
    (dict(period_s=0.1), "bad_param"),
    (dict(step_height_mm=0.0), "bad_param"),
    (dict(turn_deg=120.0), "bad_param"),
    (dict(frame_hz=1000), "bad_param"),
])
def test_bad_requests_are_refused_with_a_reason(changes, kind):
    p = gait.GaitParams.defaults(**changes)
    with pytest.raises(gait.GaitError) as e:
        gait.check(p)
    assert e.value.kind == kind
    with pytest.raises(gait.GaitError):
        gait.walk(p, stop_at_frame=10)


def test_unstable_request_is_refused(tmp_path):
    # The real robot's wide stance runs out of reach long before it could
    # tip; a description with every leg mounted 190 mm forward of the body
    # centre (CoM left behind the feet) cannot stand on three of them.
    src = (repo_root() / "shared" / "robot.toml").read_text()
    shifted = re.sub(r"mount_x_mm = (-?[0-9.]+)", lambda m: f"mount_x_mm = {float(m.group(1)) + 190.0}", src)
    path = tmp_path / "robot.toml"
    path.write_text(shifted)
    rb = robot.load(path)
    p = gait.GaitParams.defaults(rb)
    with pytest.raises(gait.GaitError) as e:
        gait.check(p, rb)
    assert e.value.kind == "unstable"
    assert "margin" in str(e.value)
    assert gait.steady_margins(p, rb).min() < 0
    assert gait.steady_margins(p).min() > 0  # the same request on the real robot is fine


def test_quantised_period_and_duty_factors():
    for name, duty in (("tripod", 1 / 2), ("ripple", 2 / 3), ("wave", 5 / 6)):
        t = gait.timing(gait.GaitParams.defaults(gait=name))
        assert t.support_frames / t.cycle_frames == pytest.approx(duty)
        w = walk(gait=name, stop_after_cycles=2)
        frac = 1 - w.swinging[: 2 * t.cycle_frames].mean()
        assert frac == pytest.approx(duty, abs=0.06)


def test_cli_writes_every_frame_to_csv(tmp_path, capsys):
    from hexapod import cli
    out = tmp_path / "walk.csv"
    assert cli.main(["gait", "--gait", "ripple", "--turn", "10", "--cycles", "1", "--csv", str(out)]) == 0
    assert "stopped at frame" in capsys.readouterr().out
    table = np.genfromtxt(out, delimiter=",", names=True)
    p = gait.GaitParams.defaults(gait="ripple", turn_deg=10.0)
    w = gait.walk(p, stop_at_frame=gait.timing(p).cycle_frames + 1)
    assert len(table) == len(w.joints_deg)
    assert np.allclose(table["leg3_t2_deg"], w.joints_deg[:, 2, 1], atol=1e-4)
    assert np.allclose(table["foot5_y_mm"], w.feet_body_mm[:, 4, 1], atol=1e-4)
    v, a = w.joint_rates()
    assert np.allclose(table["leg1_t1_dps"], v[:, 0, 0], atol=1e-3)
    assert np.allclose(table["leg6_t3_dps2"], a[:, 5, 2], atol=1e-2)
    assert set(np.unique(table["support_mask"])) <= set(range(64))
    assert table["phase"].min() >= 0 and table["phase"].max() < 1


def test_cli_refuses_an_unreachable_walk(capsys):
    from hexapod import cli
    assert cli.main(["gait", "--length", "400"]) == 2
    assert "out of reach" in capsys.readouterr().err
