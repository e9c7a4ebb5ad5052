"""Gait engine, float reference: the same scheme as ``firmware/core/gait.h``.

Time is counted in control frames. A cycle is ``n_steps`` steps of
``frames_per_step`` frames (tripod 2 steps, ripple and wave 6); a swing lasts
one step (tripod, wave) or two (ripple), so the duty factors are 1/2, 2/3 and
5/6. Every frame the body moves by ``d`` (the step length along the heading
over one support phase) and turns by ``dpsi`` (the turn per cycle over one
cycle), both in the body frame; support feet are moved by the inverse motion,
``p <- R(-dpsi) (p - d)``, so they stay still in the world, and get their
joints by IK. A swing is planned at lift-off in joint space
(:mod:`hexapod.trajectory`): lift-off joints, apex joints (IK of the point
step height above the midpoint of the foot when the swing is prepared, a
frame or a few before lift-off, and the touch-down point) and touch-down
joints, and at both ends the joint rate of the support (the leg Jacobian
applied to the foot's one-frame support displacement, see
:func:`joint_rates`). The firmware prepares a swing in two stages before its
lift-off (touch-down side two frames before, apex and lift-off rate one frame
before; two more frames per lower-numbered leg lifting off with it, so that
their IK is spread over frames); the apex and the lift-off rate use the
support's state at the second stage's frame; a swing not prepared in time (start, after a change) is
prepared at lift-off. The
touch-down point is the neutral foot carried half a support phase ahead by the
motion planned for the frame after touch-down.

Start: from the neutral stance; lift-offs start at frame ``START_FRAMES``
with the pattern's slot of leg 1, and the velocity ramps from zero over one
cycle from the frame after. Stop: the request is applied at the first frame
at which every leg that is airborne has landed (no lift-off before); the velocity ramps to
zero over one cycle; feet that are not at their neutral point step there;
the walk ends at the first frame where all feet stand at neutral and the body
is still.

:func:`walk` runs the whole state machine; it loops over lift-off events (a
few per cycle) and computes every per-frame quantity with numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .kinematics import OUT_OF_REACH, Kinematics
from . import robot as robot_mod
from . import trajectory

#: name -> (steps per cycle, steps a swing lasts, lift-off slot of each leg 1..6)
GAITS = {
    "tripod": (2, 1, (0, 1, 0, 1, 0, 1)),
    "ripple": (6, 2, (4, 2, 0, 3, 5, 1)),
    "wave": (6, 1, (2, 1, 0, 3, 4, 5)),
}
GAIT_CODES = {"tripod": 0, "ripple": 1, "wave": 2}

MIN_FRAMES_PER_STEP = 4
#: Frame of the first lift-offs (GAIT_START_FRAMES; the firmware's gait_start
#: prepares those swings, from the stance, like a preparation at lift-off).
START_FRAMES = 1
MAX_FRAMES_PER_STEP = 2000
MAX_TURN_DEG = 90.0
MAX_STEP_PER_FRAME_MM = 16.0


class GaitError(ValueError):
    """A gait request the engine refuses; ``kind`` is bad_param, unreachable,
    joint_limit or unstable (the firmware's gait_status_t)."""

    def __init__(self, kind: str, message: str):
        super().__init__(f"{kind}: {message}")
        self.kind = kind


@dataclass(frozen=True)
class GaitParams:
    step_length_mm: float
    step_height_mm: float
    period_s: float
    body_height_mm: float  # robot.toml [stance]; GaitParams.defaults() fills it
    frame_hz: int          # robot.toml [gait] frame_rate_hz
    heading_deg: float = 0.0
    turn_deg: float = 0.0
    gait: str = "tripod"

    @classmethod
    def defaults(cls, rb: robot_mod.Robot | None = None, **changes) -> "GaitParams":
        """[gait] and [stance] of the robot description, tripod, straight ahead."""
        rb = rb or robot_mod.load()
        g, s = rb.raw["gait"], rb.raw["stance"]
        p = cls(step_length_mm=float(g["step_length_mm"]), step_height_mm=float(g["step_height_mm"]),
                period_s=float(g["period_s"]), body_height_mm=float(s["body_height_mm"]),
                frame_hz=int(g["frame_rate_hz"]))
        return replace(p, **changes)


@dataclass(frozen=True)
class Timing:
    n_steps: int
    swing_steps: int
    frames_per_step: int

    @property
    def swing_frames(self) -> int:
        return self.frames_per_step * self.swing_steps

    @property
    def support_frames(self) -> int:
        return self.frames_per_step * (self.n_steps - self.swing_steps)

    @property
    def cycle_frames(self) -> int:
        return self.frames_per_step * self.n_steps


def timing(p: GaitParams, rb: robot_mod.Robot | None = None) -> Timing:
    """Quantised timing, as the firmware rounds it; GaitError when out of range."""
    rb = rb or robot_mod.load()
    if p.gait not in GAITS:
        raise GaitError("bad_param", f"unknown gait '{p.gait}' (tripod, ripple, wave)")
    max_hz = int(rb.raw["gait"]["max_frame_rate_hz"])
    if not (1 <= p.frame_hz <= max_hz):
        raise GaitError("bad_param", f"frame rate {p.frame_hz} Hz outside 1..{max_hz}")
    n, sw, _ = GAITS[p.gait]
    period_ms = int(round(p.period_s * 1000.0))
    den = 1000 * n
    fps = (period_ms * p.frame_hz + den // 2) // den
    if not (MIN_FRAMES_PER_STEP <= fps <= MAX_FRAMES_PER_STEP):
        raise GaitError("bad_param", f"period {p.period_s} s gives {fps} frames a step "
                        f"(allowed {MIN_FRAMES_PER_STEP}..{MAX_FRAMES_PER_STEP})")
    return Timing(n, sw, fps)


def steady_motion(p: GaitParams, t: Timing) -> np.ndarray:
    """Per-frame body motion (dx_mm, dy_mm, dpsi_rad) of steady walking."""
    per = p.step_length_mm / t.support_frames
    h = np.radians(p.heading_deg)
    return np.array([per * np.cos(h), per * np.sin(h), np.radians(p.turn_deg) / t.cycle_frames])


def _rot(a) -> np.ndarray:
    a = np.asarray(a, float)
    c, s = np.cos(a), np.sin(a)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def advance(n_xy, motion, half_frames2) -> np.ndarray:
    """R(a) n + R(a/2) (c d) with c = half_frames2 / 2, a = c dpsi (gait_advance)."""
    n_xy = np.asarray(n_xy, float)
    m = np.asarray(motion, float)
    c = np.asarray(half_frames2, float) / 2.0
    a = c * m[..., 2]
    d = c[..., None] * m[..., :2]
    return np.einsum("...ij,...j->...i", _rot(a), n_xy) + np.einsum("...ij,...j->...i", _rot(a / 2), d)


def neutral_feet(rb: robot_mod.Robot, body_height_mm: float) -> np.ndarray:
    """Neutral foot of every leg in {B}: stance radius along the mount direction."""
    return _kinematics(rb).stance_feet_body(height_mm=body_height_mm)


_KIN_CACHE: dict = {}


def _kinematics(rb: robot_mod.Robot) -> Kinematics:
    k = _KIN_CACHE.get(rb.sha256)
    if k is None:
        k = _KIN_CACHE[rb.sha256] = Kinematics(rb)
    return k


def support_margin(feet_xy: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Static margin (mm) of the body centre over the polygon of the feet in
    ``mask`` taken in leg order (counter-clockwise); vectorised over leading
    axes: feet_xy (..., 6, 2), mask (..., 6). -inf with fewer than 3 feet."""
    feet_xy = np.asarray(feet_xy, float)
    mask = np.asarray(mask, bool)
    n = feet_xy.shape[-2]
    idx = np.arange(n)
    # The next support leg after each leg, in counter-clockwise order.
    nxt = np.empty(mask.shape, int)
    for off in range(n, 0, -1):
        cand = (idx + off) % n
        ok = np.take_along_axis(mask, np.broadcast_to(cand, mask.shape), -1)
        nxt = np.where(ok, cand, nxt)
    a = feet_xy
    b = np.take_along_axis(feet_xy, nxt[..., None].repeat(2, -1), -2)
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    length = np.hypot(*(b - a).transpose(np.r_[a.ndim - 1, np.arange(a.ndim - 1)]))
    dist = np.where(mask & (length > 0), cross / np.where(length > 0, length, 1.0), np.inf)
    out = dist.min(-1)
    return np.where(mask.sum(-1) >= 3, out, -np.inf)


def joint_rates(rb: robot_mod.Robot, leg_idx: int, q_deg, p_xy, motion, n_sw) -> np.ndarray:
    """Joint rates (deg per unit swing time: per frame times ``n_sw``) of a
    ground foot at ``p_xy`` in {B} with joints ``q_deg`` moving with the
    support under ``motion``: the one-frame displacement R(-dpsi)(p - d) - p
    through the inverse of the leg Jacobian (gait_joint_rates)."""
    l1, l2, l3 = rb.link_lengths_mm
    p_xy = np.asarray(p_xy, float)
    m = np.asarray(motion, float)
    u = (_rot(-m[2]) @ (p_xy - m[:2]) - p_xy) * n_sw
    yaw = np.radians(rb.legs[leg_idx].mount_yaw_deg)
    lx = np.cos(yaw) * u[0] + np.sin(yaw) * u[1]
    ly = np.cos(yaw) * u[1] - np.sin(yaw) * u[0]
    t1, t2, t3 = np.radians(np.asarray(q_deg, float))
    rdot = np.cos(t1) * lx + np.sin(t1) * ly
    tang = np.cos(t1) * ly - np.sin(t1) * lx
    rh = l1 + l2 * np.cos(t2) + l3 * np.cos(t2 - t3)
    w1 = tang / rh
    w2 = -np.cos(t2 - t3) * rdot / (l2 * np.sin(t3))
    wphi = np.cos(t2) * rdot / (l3 * np.sin(t3))
    return np.degrees(np.array([w1, w2, w2 - wphi]))


def _ik_body(rb, leg_idx, pts_body) -> np.ndarray:
    """Joint angles (deg) of body-frame foot points of leg ``leg_idx`` (any
    leading shape); GaitError for an unreachable point or a joint limit."""
    k = _kinematics(rb)
    res = k.ik(k.body_to_leg(leg_idx, np.asarray(pts_body, float)))
    if not np.all(res.ok):
        bad = np.asarray(pts_body, float)[~res.ok][0]
        if np.any(res.status == OUT_OF_REACH):
            raise GaitError("unreachable", f"leg {leg_idx + 1}: foot target {np.round(bad, 1)} mm out of reach")
        raise GaitError("joint_limit", f"leg {leg_idx + 1}: foot target {np.round(bad, 1)} mm needs a joint "
                        "outside its limits")
    return res.angles_deg


def fk_body(rb, leg_idx, q_deg) -> np.ndarray:
    """Foot in {B} of joint angles (deg) of leg ``leg_idx``."""
    k = _kinematics(rb)
    return k.leg_to_body(leg_idx, k.fk(q_deg))


def check(p: GaitParams, rb: robot_mod.Robot | None = None) -> float:
    """Validates like gait_check; returns the smallest stability margin (mm)."""
    rb = rb or robot_mod.load()
    t = timing(p, rb)
    if p.step_length_mm < 0 or p.step_height_mm <= 0 or p.body_height_mm <= 0:
        raise GaitError("bad_param", "step length >= 0, step height > 0 and body height > 0 required")
    if abs(p.turn_deg) > MAX_TURN_DEG:
        raise GaitError("bad_param", f"turn {p.turn_deg} deg per cycle beyond +/-{MAX_TURN_DEG}")
    if p.step_length_mm / t.support_frames > MAX_STEP_PER_FRAME_MM:
        raise GaitError("bad_param", "body moves more than 16 mm a frame")
    m = steady_motion(p, t)
    n = neutral_feet(rb, p.body_height_mm)
    s = t.support_frames
    # Ramps last a cycle; a change holds legs one step longer for ripple.
    extra = 2 * (t.swing_steps - 1) * t.frames_per_step
    counts = np.array([0, s, -s, -s - extra, s // 2, -(s // 2)])
    pts = advance(n[:, None, :2], m, counts[None, :])              # (6, 6, 2)
    z = n[:, None, 2:3].repeat(len(counts), 1)
    ground = np.concatenate([pts, z], -1)
    td, lo, lox = pts[:, 1], pts[:, 2], pts[:, 3]
    apex_xy = np.stack([(lo + td) / 2, (lox + td) / 2, (n[:, :2] + td) / 2], 1)
    apex = np.concatenate([apex_xy, z[:, :3] + p.step_height_mm], -1)
    for i in range(len(rb.legs)):
        _ik_body(rb, i, np.concatenate([ground[i], apex[i]]))
    margin = steady_margins(p, rb).min()
    if margin <= 0:
        raise GaitError("unstable", f"stability margin {margin:.1f} mm would go negative")
    return float(margin)


def steady_margins(p: GaitParams, rb: robot_mod.Robot | None = None) -> np.ndarray:
    """Margins (mm) just after and just before each step of a steady cycle."""
    rb = rb or robot_mod.load()
    t = timing(p, rb)
    m = steady_motion(p, t)
    n = neutral_feet(rb, p.body_height_mm)
    slots = np.array(GAITS[p.gait][2])
    j = np.arange(t.n_steps)
    c = np.concatenate([j * t.frames_per_step + 1, (j + 1) * t.frames_per_step - 1])   # (2n,)
    since_lo = (c[:, None] - slots[None, :] * t.frames_per_step) % t.cycle_frames      # (2n, 6)
    mask = ~((since_lo > 0) & (since_lo < t.swing_frames))
    tau = (since_lo - t.swing_frames) % t.cycle_frames
    feet = advance(n[None, :, :2], m, t.support_frames - 2 * tau)
    return support_margin(feet, mask)


# ---- the walk ---------------------------------------------------------------
@dataclass
class _Ramp:
    frm: np.ndarray
    to: np.ndarray
    k0: int
    length: int

    def at(self, k) -> np.ndarray:
        k = np.asarray(k, float)
        f = np.clip((k - self.k0) / self.length, 0.0, 1.0)
        return self.frm + (self.to - self.frm) * f[..., None]


@dataclass
class Walk:
    """A simulated walk, one row per frame (frame 0 = the starting stance)."""

    params: GaitParams
    timing: Timing
    dt_s: float
    joints_deg: np.ndarray            #: (K, 6, 3)
    feet_body_mm: np.ndarray          #: (K, 6, 3)
    swinging: np.ndarray              #: (K, 6) bool
    body_xy_mm: np.ndarray            #: (K, 2) body origin in the world
    body_yaw_rad: np.ndarray          #: (K,)
    stopped_frame: int | None
    events: list = field(default_factory=list)   #: (frame, step, support mask) at lift-offs
    swings: list = field(default_factory=list)   #: dicts: leg, k_lo, k_td, plan data

    @property
    def t_s(self) -> np.ndarray:
        return np.arange(len(self.joints_deg)) * self.dt_s

    @property
    def support_mask(self) -> np.ndarray:
        return (~self.swinging * (1 << np.arange(6))).sum(-1)

    def feet_world_mm(self) -> np.ndarray:
        """Foot positions in the world frame (x, y; z as in the body)."""
        r = _rot(self.body_yaw_rad)
        xy = np.einsum("kij,klj->kli", r, self.feet_body_mm[..., :2]) + self.body_xy_mm[:, None, :]
        return np.concatenate([xy, self.feet_body_mm[..., 2:]], -1)

    def joint_rates(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint velocity (deg/s) and acceleration (deg/s^2), central differences."""
        v = np.gradient(self.joints_deg, self.dt_s, axis=0)
        a = np.gradient(v, self.dt_s, axis=0)
        return v, a

    def margins_mm(self) -> np.ndarray:
        return support_margin(self.feet_body_mm[..., :2], ~self.swinging)


def walk(p: GaitParams, stop_at_frame: int | None = None, max_frames: int | None = None,
         rb: robot_mod.Robot | None = None) -> Walk:
    """Simulates gait_start(p), gait_frame() every frame and, when given,
    gait_request_stop() before frame ``stop_at_frame``; runs until stopped (or
    ``max_frames``)."""
    rb = rb or robot_mod.load()
    check(p, rb)
    t = timing(p, rb)
    nlegs = len(rb.legs)
    slots = np.array(GAITS[p.gait][2])
    neutral = neutral_feet(rb, p.body_height_mm)
    if max_frames is None:
        max_frames = (stop_at_frame or 0) + 6 * t.cycle_frames + 2
    K = max_frames + 1

    steady = steady_motion(p, t)
    act = _Ramp(np.zeros(3), steady, START_FRAMES + 1, t.cycle_frames)
    pend: _Ramp | None = None
    zero = np.zeros(3)

    # --- event loop over lift-offs (and the one stop request) ---------------
    next_lo = START_FRAMES + ((slots - slots[0]) % t.n_steps) * t.frames_per_step
    assigned = np.ones(nlegs, int)        # first frame that knew each leg's next_lo
    k_td = np.zeros(nlegs, int)           # last (or planned) touch-down frame
    swing_lo = np.full(nlegs, -1)         # lift-off frame of the swing in flight
    world_foot = neutral[:, :2].copy()    # world xy of each support foot (body at origin at frame 0)
    stop_req = stop_at_frame is not None
    stopping = False
    swings: list[dict] = []

    # Body pose per frame is known as soon as the profile is: build it lazily.
    def profile(ks):
        ks = np.asarray(ks)
        if pend is None:
            return act.at(ks)
        return np.where((ks >= pend.k0)[..., None], pend.at(ks), act.at(ks))

    def still_from(k):
        r = pend if pend is not None else act
        if np.any(r.to != 0):
            return False
        return k >= r.k0 + r.length or (not np.any(r.frm != 0))

    def body_poses(prof):
        """World pose after each frame for per-frame motions prof (K, 3)."""
        psi = np.cumsum(prof[:, 2])
        psi_before = np.concatenate([[0.0], psi[:-1]])
        step = np.einsum("kij,kj->ki", _rot(psi_before), prof[:, :2])
        step[0] = 0.0
        psi = psi - prof[0, 2]
        return np.cumsum(step, 0), psi

    # The motion profile as piecewise ramps: keep a history to rebuild frames.
    history: list[tuple[int, _Ramp]] = [(0, act)]   # (first frame it rules, ramp)

    def prof_frames():
        ks = np.arange(K)
        out = np.zeros((K, 3))
        for idx, (k_from, r) in enumerate(history):
            k_to = history[idx + 1][0] if idx + 1 < len(history) else K
            sel = (ks >= k_from) & (ks < k_to)
            out[sel] = r.at(ks[sel])
        out[0] = 0.0
        return out

    def pose_at(k):
        prof = prof_frames()
        xy, psi = body_poses(prof)
        return xy[k], psi[k]

    def body_of_world(k, w):
        xy, psi = pose_at(k)
        return (w - xy) @ _rot(psi)  # R(psi)^T (w - xy)

    q_cache: dict = {}
    stopped_frame = None
    k = 0
    while True:
        cand = [int(x) for x in next_lo]
        if stop_req and not stopping:
            cand.append(stop_at_frame)
        k = min(cand)
        if k > max_frames:
            break
        if pend is not None and k >= pend.k0:
            act, pend = pend, None
        if stop_req and not stopping and k >= stop_at_frame:
            # The stop request is applied at the start of frame k.
            inflight = (swing_lo >= 0) & (swing_lo < k) & (k_td >= k)
            ks = max(k, int(k_td[inflight].max()) if inflight.any() else k)
            frm = profile(ks + 1)
            pend = _Ramp(np.asarray(frm, float), zero.copy(), ks + 1, t.cycle_frames)
            history.append((ks + 1, pend))
            ages = ks - k_td
            oldest = int(np.argmax(ages))
            next_lo = ks + ((slots - slots[oldest]) % t.n_steps) * t.frames_per_step
            assigned[:] = k
            stopping = True
            continue
        # Legs that land up to frame k are on the ground again.
        landed = (swing_lo >= 0) & (k_td <= k)
        swing_lo[landed] = -1
        legs = np.flatnonzero(next_lo == k)
        for rank, i in enumerate(legs):
            next_lo[i] = k + t.cycle_frames
            prepared_at = k - 1 - 2 * rank  # prepare_frame(): staggered before the lift-off
            if prepared_at < max(assigned[i], k_td[i], 1):
                prepared_at = k           # not prepared in time: prepared at lift-off
            assigned[i] = k + 1
            if swing_lo[i] >= 0:
                continue
            p_lo = body_of_world(k, world_foot[i])
            if stopping and still_from(k) and np.all(np.abs(p_lo - neutral[i, :2]) <= 1.0 / 16):
                continue
            ktd = k + t.swing_frames
            m = profile(ktd + 1)
            td = advance(neutral[i, :2], m, t.support_frames)
            p_prep = body_of_world(prepared_at, world_foot[i])
            apex = np.r_[(p_prep + td) / 2, neutral[i, 2] + p.step_height_mm]
            swings.append(dict(leg=i, k_lo=k, k_td=ktd, td=td, m_td=m, k_prep=prepared_at,
                               m_prep=profile(prepared_at + 1), apex=apex, p_lo=p_lo, p_prep=p_prep))
            swing_lo[i] = k
            k_td[i] = ktd
            # World position of the foot after it lands.
            xy, psi = pose_at(ktd)
            world_foot[i] = _rot(psi) @ td + xy

    prof = prof_frames()
    body_xy, body_psi = body_poses(prof)

    # --- per-frame foot positions and joints ---------------------------------
    swinging = np.zeros((K, nlegs), bool)
    feet = np.empty((K, nlegs, 3))
    feet[..., 2] = neutral[None, :, 2]
    joints = np.empty((K, nlegs, 3))
    # Support positions: world foot fixed between touch-downs.
    ks = np.arange(K)
    rinv = _rot(-body_psi)
    for i in range(nlegs):
        legsw = [s for s in swings if s["leg"] == i]
        w = np.tile(neutral[i, :2], (K, 1))
        for s in legsw:
            swinging[s["k_lo"] + 1:s["k_td"], i] = True
            xy, psi = body_xy[s["k_td"]], body_psi[s["k_td"]]
            w[s["k_td"]:] = _rot(psi) @ s["td"] + xy
        feet[:, i, :2] = np.einsum("kij,kj->ki", rinv, w - body_xy)
        sup = ~swinging[:, i]
        joints[sup, i] = _ik_body(rb, i, feet[sup, i])
    # Swings in time order (a swing's lift-off rate may come from the one before).
    for s in sorted(swings, key=lambda s: s["k_lo"]):
        i, klo, ktd = s["leg"], s["k_lo"], s["k_td"]
        z = neutral[i, 2]
        pts = np.array([np.r_[s["td"], z], s["apex"]])
        q_td, q_m = _ik_body(rb, i, pts)
        q0 = joints[klo, i]
        n_sw = ktd - klo
        kp = s["k_prep"]  # the lift-off rate is the support's when the swing was prepared
        v0 = joint_rates(rb, i, joints[kp, i], feet[kp, i, :2], s["m_prep"], n_sw)
        v1 = joint_rates(rb, i, q_td, s["td"], s["m_td"], n_sw)
        sfr = (np.arange(klo + 1, ktd) - klo)[:, None] / n_sw
        joints[klo + 1:ktd, i] = trajectory.swing(sfr, q0, q_m, q_td, v0, v1)
        joints[ktd, i] = q_td
        s.update(q_lo=q0, q_m=q_m, q_td=q_td, v0=v0, v1=v1, n_sw=n_sw)
        feet[klo + 1:ktd, i] = fk_body(rb, i, joints[klo + 1:ktd, i])

    # --- stop frame ------------------------------------------------------------
    if stop_req:
        dev = np.abs(feet[..., :2] - neutral[None, :, :2]).max(-1) <= 1.0 / 16
        quiet = np.all(prof[1:] == 0, axis=1)
        still_after = np.flip(np.cumprod(np.flip(np.r_[quiet, True]))).astype(bool)  # still from k+1 on
        ok = (~swinging).all(1) & dev.all(1) & still_after[:K] & (ks >= stop_at_frame)
        hits = np.flatnonzero(ok)
        if hits.size:
            stopped_frame = int(hits[0])
            K2 = stopped_frame + 1
            joints, feet, swinging = joints[:K2], feet[:K2], swinging[:K2]
            body_xy, body_psi = body_xy[:K2], body_psi[:K2]
            swings = [s for s in swings if s["k_lo"] < K2]

    events = []
    for step, klo in enumerate(sorted({s["k_lo"] for s in swings}), start=1):
        mask = int((~swinging[min(klo + 1, len(swinging) - 1)] * (1 << np.arange(nlegs))).sum())
        events.append((klo, step, mask))
    return Walk(params=p, timing=t, dt_s=1.0 / p.frame_hz, joints_deg=joints, feet_body_mm=feet,
                swinging=swinging, body_xy_mm=body_xy, body_yaw_rad=body_psi,
                stopped_frame=stopped_frame, events=events, swings=swings)
