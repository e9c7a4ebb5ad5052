"""Figures of the dynamics toolkit (matplotlib, Agg backend, PNG and SVG).

Each function writes ``<out_dir>/<stem>.png`` and ``.svg`` and returns the
paths. Inputs are plain arrays, so any caller (simulate, compare) can use them.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

JOINT_LABELS = ("coxa", "femur", "tibia")


def _save(fig, out_dir, stem: str) -> list[Path]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{stem}.png", out / f"{stem}.svg"]
    fig.tight_layout()
    for p in paths:
        fig.savefig(p, dpi=120)
    plt.close(fig)
    return paths


def _legs_grid(n_legs: int):
    fig, axes = plt.subplots(2, (n_legs + 1) // 2, figsize=(12, 6), sharex=True, squeeze=False)
    return fig, axes.ravel()


def foot_forces(t_s, forces_N, support, leg_names, out_dir, *, constrained_N=None,
                stem="foot_forces") -> list[Path]:
    """Fig 10: reaction force components of each foot over the cycle."""
    f = np.asarray(forces_N)
    fig, axes = _legs_grid(f.shape[1])
    for leg, ax in enumerate(axes[: f.shape[1]]):
        ax.plot(t_s, f[:, leg, 2], label="f_z (eq 20)", color="C0")
        ax.plot(t_s, f[:, leg, 0], label="f_x", color="C1", lw=0.8)
        ax.plot(t_s, f[:, leg, 1], label="f_y", color="C2", lw=0.8)
        if constrained_N is not None:
            ax.plot(t_s, np.asarray(constrained_N)[:, leg, 2], "--", color="C3", label="f_z (cone QP)")
        ax.fill_between(t_s, 0, 1, where=~np.asarray(support)[:, leg], transform=ax.get_xaxis_transform(),
                        color="0.9", label="swing")
        ax.set_title(f"leg {leg + 1} {leg_names[leg]}")
        ax.set_ylabel("force [N]")
        ax.grid(alpha=0.3)
    for ax in axes[-((f.shape[1] + 1) // 2):]:
        ax.set_xlabel("time [s]")
    axes[0].legend(fontsize=7)
    return _save(fig, out_dir, stem)


def joint_torques(t_s, tau_Nm, leg_names, out_dir, *, stall_torque_Nm=None, stem="joint_torques") -> list[Path]:
    """Joint torques of every leg (eq 16 with the foot forces)."""
    tau = np.asarray(tau_Nm)
    fig, axes = _legs_grid(tau.shape[1])
    for leg, ax in enumerate(axes[: tau.shape[1]]):
        for j in range(3):
            ax.plot(t_s, tau[:, leg, j], label=JOINT_LABELS[j])
        if stall_torque_Nm is not None:
            for s in (-stall_torque_Nm, stall_torque_Nm):
                ax.axhline(s, color="k", lw=0.6, ls=":")
        ax.set_title(f"leg {leg + 1} {leg_names[leg]}")
        ax.set_ylabel("torque [N m]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    return _save(fig, out_dir, stem)


def foot_trajectories(feet_body_m, support, leg_names, out_dir, stem="foot_trajectories") -> list[Path]:
    """Foot paths in the body frame: top view and side view."""
    p = np.asarray(feet_body_m) * 1000.0
    s = np.asarray(support)
    fig, (top, side) = plt.subplots(1, 2, figsize=(12, 5))
    for leg in range(p.shape[1]):
        c = f"C{leg}"
        top.plot(p[:, leg, 0], p[:, leg, 1], color=c, label=f"{leg + 1} {leg_names[leg]}")
        side.plot(p[:, leg, 0], p[:, leg, 2], color=c)
        st = s[:, leg]
        side.plot(p[st, leg, 0], p[st, leg, 2], ".", color=c, ms=2)
    top.set_xlabel("x [mm]"), top.set_ylabel("y [mm]"), top.set_aspect("equal"), top.set_title("top view (body frame)")
    side.set_xlabel("x [mm]"), side.set_ylabel("z [mm]"), side.set_title("side view; dots: support")
    top.legend(fontsize=7)
    for ax in (top, side):
        ax.grid(alpha=0.3)
    return _save(fig, out_dir, stem)


def measured_vs_simulated(t_s, measured_N, simulated_N, title: str, out_dir, stem: str) -> list[Path]:
    """Fig 14: a measured foot force against the simulated one."""
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(t_s, measured_N, label="measured", lw=0.9)
    ax.plot(t_s, simulated_N, label="simulated", lw=1.4)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("normal force [N]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    return _save(fig, out_dir, stem)
