"""Joint torques and foot forces of a whole walk: the dynamics pipeline.

From joint trajectories of the six legs and their support flags (a simulated
gait or a recorded log) to foot positions, the body wrench (eq 17), both foot
force distributions (eq 20 and the friction-cone QP), joint torques (eq 16)
and the static stability margin, vectorised over samples.

Paper assumptions kept: the centre of mass is the body centre and carries the
whole mass M = m_body + 6 m_leg; swing legs exert no force on the body. Feet,
forces and the body's motion are in body axes (z up, body level).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from . import dynamics, forces, gait, kinematics
from . import robot as robot_mod

#: Gaits the gait reference walks.
GAITS = tuple(gait.GAITS)

#: Samples per pipeline chunk.
_CHUNK = 1 << 13


@dataclass
class Analysis:
    t_s: np.ndarray                 #: (N,)
    feet_body_m: np.ndarray         #: (N, 6, 3) feet in the body frame (COM at origin)
    support: np.ndarray             #: (N, 6) bool
    wrench: np.ndarray              #: (N, 6) eq 17
    min_norm_N: np.ndarray          #: (N, 6, 3) eq 20
    constrained_N: np.ndarray       #: (N, 6, 3) QP (NaN where infeasible)
    qp_solved: np.ndarray           #: (N,) bool
    qp_feasible: np.ndarray         #: (N,) bool
    violations: forces.Violations   #: of the eq 20 answer
    tau_Nm: np.ndarray              #: (N, 6, 3) joint torques with the foot forces
    margin_m: np.ndarray            #: (N,) static stability margin
    mu: float | None
    q_rad: np.ndarray               #: (N, 6, 3) joint angles, rates, accelerations
    qd_rad_s: np.ndarray
    qdd_rad_s2: np.ndarray


def feet_in_body(rb: robot_mod.Robot, q_rad: np.ndarray) -> np.ndarray:
    """Foot positions (N, 6, 3) in the body frame, m, from joint angles (N, 6, 3), rad.

    Eq 2 and the leg mounts of the reference kinematics, all legs at once.
    """
    kin = kinematics.Kinematics(rb)
    legs = np.arange(len(rb.legs))
    return kin.leg_to_body(legs, kin.fk(np.degrees(q_rad))) / 1000.0


def analyse(rb: robot_mod.Robot, t_s, q_rad, qd_rad_s, qdd_rad_s2, support, *,
            body_acc_mps2=None, body_omega_rad_s=None, body_domega_rad_s2=None,
            mu: float | None = None) -> Analysis:
    """Run the pipeline on (N, 6, 3) joint arrays and (N, 6) support flags.

    Torques use the constrained forces, which equal eq 20's wherever eq 20 is
    within the contact limits; where no admissible distribution exists they
    fall back to eq 20's.
    """
    q, qd, qdd = (np.asarray(a, dtype=float) for a in (q_rad, qd_rad_s, qdd_rad_s2))
    n = q.shape[0]
    if q.shape != (n, len(rb.legs), 3) or qd.shape != q.shape or qdd.shape != q.shape:
        raise ValueError(f"joint arrays must be (N, {len(rb.legs)}, 3), got {q.shape}, {qd.shape}, {qdd.shape}")
    sup = np.asarray(support, dtype=bool)
    if sup.shape != (n, len(rb.legs)):
        raise ValueError(f"support must be (N, {len(rb.legs)}), got {sup.shape}")
    t = np.asarray(t_s, dtype=float)
    if t.shape != (n,):
        raise ValueError(f"t_s must have one time per sample ({n}), got shape {t.shape}")
    model = dynamics.leg_model(rb)
    zero = np.zeros((n, 3))
    acc = zero if body_acc_mps2 is None else np.broadcast_to(body_acc_mps2, (n, 3))
    w = zero if body_omega_rad_s is None else np.broadcast_to(body_omega_rad_s, (n, 3))
    dw = zero if body_domega_rad_s2 is None else np.broadcast_to(body_domega_rad_s2, (n, 3))
    out = {k: np.empty((n, len(rb.legs), 3)) for k in ("feet", "f0", "fc", "tau")}
    out.update(W=np.empty((n, 6)), margin=np.empty(n), deficit=np.empty(n), excess=np.empty(n),
               ratio=np.empty(n), solved=np.empty(n, bool), feasible=np.empty(n, bool))
    # Chunks keep every temporary in cache; samples are independent.
    for lo in range(0, n, _CHUNK):
        sl = slice(lo, min(n, lo + _CHUNK))
        _chunk(rb, model, q[sl], qd[sl], qdd[sl], sup[sl], acc[sl], w[sl], dw[sl], mu,
               {k: v[sl] for k, v in out.items()})
    viol = forces.Violations(out["deficit"], out["excess"], out["ratio"])
    return Analysis(t, out["feet"], sup, out["W"], out["f0"], out["fc"],
                    out["solved"], out["feasible"], viol, out["tau"], out["margin"], mu, q, qd, qdd)


def _chunk(rb, model, q, qd, qdd, sup, acc, w, dw, mu, out) -> None:
    feet = feet_in_body(rb, q)
    W = forces.body_wrench(rb.total_mass_kg, acc, gravity_mps2=float(rb.raw["robot"]["gravity_mps2"]),
                           inertia_kgm2=forces.body_inertia_kgm2(rb), omega_rad_s=w, domega_rad_s2=dw)
    f0 = forces.min_norm_forces(feet, W, sup)
    dist = forces.constrained_forces(feet, W, sup, mu=mu, min_norm_N=f0)
    f_tau = dist.forces_N if dist.feasible.all() else np.where(dist.feasible[:, None, None], dist.forces_N, f0)
    still = not (acc.any() or w.any() or dw.any())
    for leg in rb.legs:
        grf = dynamics.body_to_leg(leg, f_tau[:, leg.index])
        base = {} if still else dynamics.leg_base_motion(leg, acc, w, dw)
        out["tau"][:, leg.index] = dynamics.joint_torques(model, q[:, leg.index], qd[:, leg.index],
                                                          qdd[:, leg.index], grf, **base)
    out["feet"][:] = feet
    out["W"][:] = W
    out["f0"][:] = f0
    out["fc"][:] = dist.forces_N
    out["solved"][:] = dist.solved
    out["feasible"][:] = dist.feasible
    v = dist.min_norm_violations
    out["deficit"][:], out["excess"][:], out["ratio"][:] = v.normal_deficit_N, v.friction_excess_N, v.friction_ratio
    out["margin"][:] = forces.stability_margin(feet, sup)


# --- CSV, cycle and figures -------------------------------------------------------

def csv_columns(rb: robot_mod.Robot) -> list[str]:
    """Columns of ``hexapod simulate --out``; legs by number (1 LF ... 6 RF)."""
    cols = ["t_s"]
    for leg in rb.legs:
        k = f"leg{leg.number}"
        for j in robot_mod.JOINTS:
            cols += [f"{k}_{j}_deg", f"{k}_{j}_dps", f"{k}_{j}_dps2", f"{k}_{j}_tau_Nm"]
        cols += [f"{k}_fx_N", f"{k}_fy_N", f"{k}_fz_N", f"{k}_fx_qp_N", f"{k}_fy_qp_N", f"{k}_fz_qp_N",
                 f"{k}_foot_x_mm", f"{k}_foot_y_mm", f"{k}_foot_z_mm", f"{k}_support"]
    cols += ["stability_margin_mm", "minnorm_pull_N", "minnorm_friction_excess_N", "qp_solved", "qp_feasible"]
    return cols


def table(a: Analysis) -> np.ndarray:
    """The CSV's numbers, one row per sample, in :func:`csv_columns` order."""
    n, L, _ = a.q_rad.shape
    per_leg = []
    for leg in range(L):
        parts = []
        for j in range(3):
            parts += [np.degrees(a.q_rad[:, leg, j]), np.degrees(a.qd_rad_s[:, leg, j]),
                      np.degrees(a.qdd_rad_s2[:, leg, j]), a.tau_Nm[:, leg, j]]
        parts += [a.min_norm_N[:, leg, k] for k in range(3)] + [a.constrained_N[:, leg, k] for k in range(3)]
        parts += [a.feet_body_m[:, leg, k] * 1000.0 for k in range(3)] + [a.support[:, leg].astype(float)]
        per_leg.append(np.column_stack(parts))
    tail = np.column_stack((a.margin_m * 1000.0, a.violations.normal_deficit_N, a.violations.friction_excess_N,
                            a.qp_solved.astype(float), a.qp_feasible.astype(float)))
    return np.hstack([a.t_s[:, None]] + per_leg + [tail])


def write_csv(a: Analysis, rb: robot_mod.Robot, path, header_comments: list[str] = ()) -> None:
    """Write the time series; ``header_comments`` become leading ``#`` lines."""
    with open(path, "w") as f:
        for c in header_comments:
            f.write(f"# {c}\n")
        f.write(",".join(csv_columns(rb)) + "\n")
        np.savetxt(f, table(a), delimiter=",", fmt="%.6g")


def plot_all(a: Analysis, rb: robot_mod.Robot, out_dir) -> list:
    from . import plots

    names = [leg.name for leg in rb.legs]
    paths = plots.foot_forces(a.t_s, a.min_norm_N, a.support, names, out_dir,
                              constrained_N=a.constrained_N if a.mu is not None or a.qp_solved.any() else None)
    paths += plots.joint_torques(a.t_s, a.tau_Nm, names, out_dir,
                                 stall_torque_Nm=float(rb.raw["servo"]["stall_torque_nm"]))
    paths += plots.foot_trajectories(a.feet_body_m, a.support, names, out_dir)
    return paths


# --- the simulated walk -------------------------------------------------------------

@dataclass(frozen=True)
class GaitParams:
    """What ``hexapod simulate`` walks; :meth:`from_robot` fills the defaults."""

    gait: str
    length_mm: float
    height_mm: float
    period_s: float
    heading_deg: float
    turn_deg: float
    rate_hz: float
    cycles: int
    mu: float

    @classmethod
    def from_robot(cls, rb: robot_mod.Robot, **given) -> "GaitParams":
        g = rb.raw["gait"]
        mu = rb.raw.get("contact", {}).get("foot_friction_mu")
        if mu is None:
            raise robot_mod.DescriptionError("[contact] foot_friction_mu missing from the robot description")
        dflt = {"gait": "tripod", "length_mm": float(g["step_length_mm"]), "height_mm": float(g["step_height_mm"]),
                "period_s": float(g["period_s"]), "heading_deg": 0.0, "turn_deg": 0.0,
                "rate_hz": float(g["frame_rate_hz"]), "cycles": 3,
                "mu": float(mu)}
        unknown = set(given) - set(dflt)
        if unknown:
            raise ValueError(f"unknown gait parameter(s) {sorted(unknown)}")
        p = cls(**{k: (given[k] if given.get(k) is not None else v) for k, v in dflt.items()})
        p.check()
        return p

    def check(self) -> None:
        if self.gait not in GAITS:
            raise ValueError(f"gait {self.gait!r}: choose one of {', '.join(GAITS)}")
        for name in ("period_s", "rate_hz", "mu"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.height_mm < 0 or self.length_mm < 0:
            raise ValueError("step length and height must not be negative")
        if not 1 <= self.cycles <= 10000:
            raise ValueError(f"cycles must be 1..10000, got {self.cycles}")

    def describe(self) -> str:
        return (f"{self.gait} length {self.length_mm:g} mm height {self.height_mm:g} mm period {self.period_s:g} s "
                f"heading {self.heading_deg:g} deg turn {self.turn_deg:g} deg/cycle, {self.cycles} cycles "
                f"at {self.rate_hz:g} Hz, mu {self.mu:g}")


def _gait_params(rb: robot_mod.Robot, params: GaitParams):
    frame_hz = int(min(round(params.rate_hz), int(rb.raw["gait"]["max_frame_rate_hz"])))
    return gait.GaitParams.defaults(rb, step_length_mm=params.length_mm, step_height_mm=params.height_mm,
                                    period_s=params.period_s, heading_deg=params.heading_deg,
                                    turn_deg=params.turn_deg, gait=params.gait, frame_hz=max(1, frame_hz))


def gait_samples(rb: robot_mod.Robot, params: GaitParams) -> dict:
    """Joint trajectories of the gait reference (:mod:`hexapod.gait`): start
    from standing, ``cycles`` cycles from the first lift-off (frame 1), stop.

    The gait runs at its frame rate (at most the robot's maximum); a higher
    ``rate_hz`` resamples angles, rates and accelerations linearly. Rates and
    accelerations are the gait's central differences. Body acceleration and
    yaw rate come from the gait's body pose, in body axes.
    """
    gp = _gait_params(rb, params)
    timing = gait.timing(gp, rb)
    w = gait.walk(gp, stop_at_frame=1 + params.cycles * timing.cycle_frames, rb=rb)
    dt = w.dt_s
    q = np.radians(w.joints_deg)
    qd, qdd = (np.radians(x) for x in w.joint_rates())
    xy = w.body_xy_mm / 1000.0
    v = np.gradient(xy, dt, axis=0)
    acc_w = np.gradient(v, dt, axis=0)
    c, s = np.cos(w.body_yaw_rad), np.sin(w.body_yaw_rad)
    acc = np.stack((c * acc_w[:, 0] + s * acc_w[:, 1], -s * acc_w[:, 0] + c * acc_w[:, 1],
                    np.zeros(len(c))), axis=1)
    yaw_rate = np.gradient(w.body_yaw_rad, dt)
    omega = np.zeros((len(c), 3))
    omega[:, 2] = yaw_rate
    domega = np.zeros_like(omega)
    domega[:, 2] = np.gradient(yaw_rate, dt)
    t = w.t_s
    out = {"t_s": t, "q_rad": q, "qd_rad_s": qd, "qdd_rad_s2": qdd, "support": ~w.swinging,
           "body_acc_mps2": acc, "body_omega_rad_s": omega, "body_domega_rad_s2": domega,
           "cycle_start_s": 1 * dt, "frame_hz": gp.frame_hz}
    if params.rate_hz > gp.frame_hz:
        tn = np.arange(0.0, t[-1] + 1e-12, 1.0 / params.rate_hz)
        # nearest frame for the support flags: a frame's flags hold until the next
        k = np.minimum(np.floor(tn / dt + 1e-9).astype(int), len(t) - 1)
        for key in ("q_rad", "qd_rad_s", "qdd_rad_s2", "body_acc_mps2", "body_omega_rad_s", "body_domega_rad_s2"):
            a = out[key]
            flat = a.reshape(len(t), -1)
            out[key] = np.stack([np.interp(tn, t, flat[:, j]) for j in range(flat.shape[1])],
                                axis=1).reshape((len(tn),) + a.shape[1:])
        out["support"] = out["support"][k]
        out["t_s"] = tn
    return out


def run(rb: robot_mod.Robot, params: GaitParams) -> Analysis:
    """Walk the gait reference and analyse every sample."""
    g = gait_samples(rb, params)
    return analyse(rb, g["t_s"], g["q_rad"], g["qd_rad_s"], g["qdd_rad_s2"], g["support"],
                   body_acc_mps2=g["body_acc_mps2"], body_omega_rad_s=g["body_omega_rad_s"],
                   body_domega_rad_s2=g["body_domega_rad_s2"], mu=params.mu)


def steady_cycle(rb: robot_mod.Robot, params: GaitParams, *, use_qp: bool = False):
    """One steady gait period of normal forces, phase 0 at a cycle start (for compare)."""
    from .compare import Cycle

    p = replace(params, cycles=max(3, params.cycles))
    g = gait_samples(rb, p)
    a = analyse(rb, g["t_s"], g["q_rad"], g["qd_rad_s"], g["qdd_rad_s2"], g["support"],
                body_acc_mps2=g["body_acc_mps2"], body_omega_rad_s=g["body_omega_rad_s"],
                body_domega_rad_s2=g["body_domega_rad_s2"], mu=p.mu)
    # the second cycle from the first lift-off: past the start ramp, before the stop
    T = p.period_s
    t0 = g["cycle_start_s"] + T
    sel = (a.t_s >= t0 - 1e-9) & (a.t_s < t0 + T - 1e-9)
    f = a.constrained_N if use_qp else a.min_norm_N
    fz = np.nan_to_num(f[sel, :, 2])
    return Cycle(a.t_s[sel] - t0, fz, a.support[sel], T)


def summary(a: Analysis, rb: robot_mod.Robot) -> str:
    """Peaks per leg: normal force and joint torques, against the servo's stall torque."""
    stall = float(rb.raw["servo"]["stall_torque_nm"])
    lines = [f"stability margin min {np.nanmin(a.margin_m) * 1000:.1f} mm"]
    for leg in rb.legs:
        i = leg.index
        tau = np.abs(a.tau_Nm[:, i]).max(axis=0)
        lines.append(f"  leg {leg.number} {leg.name}: fz max {a.min_norm_N[:, i, 2].max():6.2f} N, "
                     f"|tau| max coxa {tau[0]:.3f} femur {tau[1]:.3f} tibia {tau[2]:.3f} N m "
                     f"({100 * tau.max() / stall:.0f} % of stall)")
    return "\n".join(lines)
