"""The firmware's gait engine (portable C in libhexcore.so, through ctypes)
against the float reference hexapod.gait: same joints within 0.1 degree over
whole walks of every gait, same phase events, same stop."""

import ctypes as C

import numpy as np
import pytest

from hexapod import gait, paths

BAM_DEG = 360.0 / 65536.0


class Params(C.Structure):
    _fields_ = [("step_length_q4mm", C.c_int16), ("step_height_q4mm", C.c_int16),
                ("period_ms", C.c_uint16), ("heading_bam", C.c_int16), ("turn_bam", C.c_int16),
                ("body_height_q4mm", C.c_int16), ("type", C.c_uint8), ("frame_hz", C.c_uint16)]


class Joints(C.Structure):
    _fields_ = [("t1", C.c_int16), ("t2", C.c_int16), ("t3", C.c_int16)]


class Vec(C.Structure):
    _fields_ = [("x", C.c_int16), ("y", C.c_int16), ("z", C.c_int16)]


class Events(C.Structure):
    _fields_ = [("phase_changed", C.c_bool), ("stopped", C.c_bool), ("step", C.c_uint16),
                ("support_mask", C.c_uint8)]


@pytest.fixture(scope="module")
def core():
    lib_path = paths.core_library()
    if not lib_path.exists():
        pytest.fail(f"{lib_path} missing: build with `make native` first")
    lib = C.CDLL(str(lib_path))
    lib.gait_margin_q4mm.restype = C.c_int16
    lib.gait_check.argtypes = [C.POINTER(Params), C.POINTER(C.c_int16)]
    return lib


def to_c(p: gait.GaitParams) -> Params:
    q4 = lambda mm: int(round(mm * 16))
    bam = lambda deg: int(round(deg / BAM_DEG))
    return Params(q4(p.step_length_mm), q4(p.step_height_mm), int(round(p.period_s * 1000)), bam(p.heading_deg),
                  bam(p.turn_deg), q4(p.body_height_mm), gait.GAIT_CODES[p.gait], p.frame_hz)


def run_firmware(lib, p, stop_at_frame, max_frames=5000):
    cp = to_c(p)
    assert lib.gait_start(C.byref(cp)) == 0
    q = (Joints * 6)()
    feet = (Vec * 6)()
    ev = Events()
    joints, foot, events, margins = [], [], [], []
    for k in range(1, max_frames + 1):
        if k == stop_at_frame:
            assert lib.gait_request_stop() == 0
        assert lib.gait_frame_joints(q, C.byref(ev)) == 0, f"frame {k}"
        lib.gait_feet_body(feet)
        joints.append([[j.t1, j.t2, j.t3] for j in q])
        foot.append([[f.x, f.y, f.z] for f in feet])
        if ev.phase_changed:
            events.append((k, ev.step, ev.support_mask))
            margins.append(lib.gait_margin_q4mm() / 16.0)
        if ev.stopped:
            break
    assert lib.gait_walking() == 0
    return np.array(joints) * BAM_DEG, np.array(foot) / 16.0, events, np.array(margins), k


CASES = [(g, h, t) for g in ("tripod", "ripple", "wave") for h, t in ((0.0, 0.0), (45.0, 20.0), (-120.0, -30.0))]


@pytest.mark.parametrize("name, heading, turn", CASES)
def test_firmware_joints_follow_the_reference_within_a_tenth_of_a_degree(core, name, heading, turn):
    p = gait.GaitParams.defaults(gait=name, heading_deg=heading, turn_deg=turn)
    t = gait.timing(p)
    stop = 2 * t.cycle_frames + 7
    ref = gait.walk(p, stop_at_frame=stop)
    q, _, events, margins, last = run_firmware(core, p, stop)
    assert last == ref.stopped_frame                    # stops on the same frame
    assert len(q) == len(ref.joints_deg) - 1            # reference row 0 is the stance
    err = np.abs(q - ref.joints_deg[1:])
    assert err.max() <= 0.1, f"worst {err.max():.3f} deg at {np.unravel_index(err.argmax(), err.shape)}"
    assert [(k, m) for k, _, m in events] == [(k, m) for k, _, m in ref.events]
    assert np.all(margins > 0)
    # The firmware's margin is of the feet left on the ground after the
    # lift-off: the reference's next frame (one frame of motion apart).
    assert np.allclose(margins, ref.margins_mm()[[k + 1 for k, _, _ in events]], atol=1.5)


@pytest.mark.parametrize("name", ["tripod", "ripple", "wave"])
def test_firmware_apex_clearance_is_the_step_height(core, name):
    p = gait.GaitParams.defaults(gait=name, period_s=2.4, frame_hz=100)  # even swings
    t = gait.timing(p)
    ref = gait.walk(p, stop_at_frame=2 * t.cycle_frames)
    _, feet, _, _, _ = run_firmware(core, p, 2 * t.cycle_frames)
    for s in ref.swings:
        apex = (s["k_lo"] + s["k_td"]) // 2
        z = feet[apex - 1, s["leg"], 2]                 # firmware row k-1 is frame k
        assert z + p.body_height_mm == pytest.approx(p.step_height_mm, abs=0.15)


def test_firmware_check_agrees_with_the_reference(core):
    margin = C.c_int16()
    for name in ("tripod", "ripple", "wave"):
        p = gait.GaitParams.defaults(gait=name)
        assert core.gait_check(C.byref(to_c(p)), C.byref(margin)) == 0
        assert margin.value / 16.0 == pytest.approx(gait.check(p), abs=0.3)
    for changes, code in ((dict(step_length_mm=400.0), 2), (dict(body_height_mm=260.0), 2),
                          (dict(period_s=0.1), 1), (dict(turn_deg=120.0), 1)):
        p = gait.GaitParams.defaults(**changes)
        with pytest.raises(gait.GaitError):
            gait.check(p)
        assert core.gait_check(C.byref(to_c(p)), None) == code
