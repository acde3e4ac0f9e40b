"""Figures (the paper's 5-11 plus the baseline comparison), report.md and summary.json for a pipeline run."""
from __future__ import annotations

import json
import os

import numpy as np

from .pipeline import RunResult, summary


def write_atomic(path: str, text: str) -> None:
    """Writes text to path through a temporary file and a rename, so that an interrupted run never leaves a
    half-written file: the old one or the new one, whole."""
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figures(r: RunResult, out: str) -> list:
    plt = _plt()
    sc, log, base = r.scenario, r.logs["controller"], r.logs["baseline"]
    t = log.t
    written = []

    def save(fig, name):
        fig.tight_layout()
        path = os.path.join(out, name)
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(name)

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(np.arange(len(r.plan.cost_history)), r.plan.cost_history, "D-", ms=4)
    ax.set_xlabel("iteration")
    ax.set_ylabel(r"cost $\|\tau_f\|^2$ (N$^2$ m$^2$)")
    ax.set_title(f"Offline problem (27): {sc.backend}, {r.plan.iterations} iterations")
    ax.grid(True, alpha=0.3)
    save(fig, "fig5_planner_cost.png")

    axes = ["x", "y"] if sc.model.floating_base.name == "Planar" else ["x", "y", "z"]
    for k, axis in enumerate(axes):
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(t, r.desired_ee[:, k], "--", label="desired")
        ax.plot(t, log.end_effector[:, k], label="actual")
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"{axis}$_D$ (m)")
        ax.set_title(f"End-effector {axis}(t)")
        ax.legend()
        ax.grid(True, alpha=0.3)
        save(fig, {0: "fig6_ee_x.png", 1: "fig7_ee_y.png", 2: "fig7z_ee_z.png"}[k])

    fig, ax = plt.subplots(figsize=(6, 5))
    n = r.plane.normal
    if len(axes) == 2:
        ax.plot(r.desired_ee[:, 0], r.desired_ee[:, 1], "--", label="desired")
        ax.plot(log.end_effector[:, 0], log.end_effector[:, 1], label="actual")
        tang = np.array([n[1], -n[0]])
        ends = np.array([r.r_D0[:2] - 0.08 * tang, r.r_D0[:2] + 0.08 * tang])
        ax.plot(ends[:, 0], ends[:, 1], "k-", lw=2, label="environment plane")
        ax.plot(*r.target[:2], "r*", ms=10, label="target")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.axis("equal")
    else:
        u = sc.slide / max(np.linalg.norm(sc.slide), 1e-12)
        proj = lambda p: np.c_[(p - r.r_D0) @ u, (p - r.r_D0) @ n]  # noqa: E731
        d, a = proj(r.desired_ee), proj(log.end_effector)
        ax.plot(d[:, 0], d[:, 1], "--", label="desired")
        ax.plot(a[:, 0], a[:, 1], label="actual")
        ax.axhline(0.0, color="k", lw=2, label="environment plane")
        ax.plot(*proj(r.target[None])[0], "r*", ms=10, label="target")
        ax.set_xlabel("along the slide direction (m)")
        ax.set_ylabel("along the plane normal (m)")
    ax.set_title("End-effector path")
    ax.legend()
    ax.grid(True, alpha=0.3)
    save(fig, "fig8_ee_path.png")

    fig, ax = plt.subplots(figsize=(7, 4.5))
    names = sc.model.actuated_joint_names()
    if len(names) <= 8:
        for i, nm in enumerate(names):
            ax.plot(t, log.tau[:, i], label=f"tau({i + 1}) {nm}")
        lim = sc.torque_limit.max()
        ax.axhline(lim, color="r", ls=":", label="limits")
        ax.axhline(-lim, color="r", ls=":")
        ax.set_ylabel("tau (N m)")
    else:
        for i, nm in enumerate(names):
            ax.plot(t, log.tau[:, i] / sc.torque_limit[i], lw=1, label=nm)
        ax.axhline(1.0, color="r", ls=":", label="limits")
        ax.axhline(-1.0, color="r", ls=":")
        ax.set_ylabel("tau / limit")
    ax.set_xlabel("t (s)")
    ax.set_title("Joint torques of the QP controller")
    ax.legend(fontsize=6, ncol=2)
    ax.grid(True, alpha=0.3)
    save(fig, "fig9_torques.png")

    fig, ax = plt.subplots(figsize=(6, 4))
    for i, f in enumerate(sc.feet):
        ax.plot(t, log.normal_force[:, i], label=f"N_{f}")
    ax.axhline(sc.min_normal_force, color="r", ls=":", label="N_L")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("normal force (N)")
    ax.set_title("Normal reactions at the feet")
    ax.legend()
    ax.grid(True, alpha=0.3)
    save(fig, "fig10_normal_forces.png")

    def ratio_plot(ax, lg, title):
        for i, f in enumerate(sc.feet):
            ax.plot(lg.t, lg.friction_ratio[:, i], label=f"f/N at {f}")
        ax.axhspan(-sc.friction_ratio, sc.friction_ratio, color="g", alpha=0.1, label="+-zeta")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("f/N" if len(axes) == 2 else "|f|/N")
        ax.set_title(title)
        ax.legend(fontsize=7)
        ax.grid(True, alpha=0.3)

    fig, ax = plt.subplots(figsize=(6, 4))
    ratio_plot(ax, log, "Friction ratio, QP controller (26)")
    save(fig, "fig11_friction_ratio.png")

    fig, axs = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    ratio_plot(axs[0], log, "QP controller (26)")
    ratio_plot(axs[1], base, "Baseline: eq. (24) alone")
    save(fig, "fig12_baseline_friction_ratio.png")

    # The plane force against its target; beside it, when the run tracked a joint-space reference, the same plan
    # tracked through the stance-consistent task-space reference.
    fig, ax = plt.subplots(figsize=(6.5, 4))
    ax.plot(t, log.plane_force, label=f"{r.reference['kind']} reference "
            f"(foot drift {r.reference['max_foot_drift_m'] * 1e3:.3g} mm)")
    if "task_space" in r.logs:
        ts = r.logs["task_space"]
        ax.plot(ts.t, ts.plane_force, label="task-space reference (feet on their anchors)")
    ax.axhline(sc.press_force, color="k", ls=":", label="target")
    ax.axhline(1.05 * sc.press_force, color="r", ls=":", lw=0.8, label="1.05 x target")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("plane force (N)")
    ax.set_title("Force on the compliant plane")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    save(fig, "fig13_plane_force.png")
    return written


def write_report(r: RunResult, out: str) -> dict:
    """Writes the figures, report.md and summary.json into out; returns the summary."""
    os.makedirs(out, exist_ok=True)
    figs = figures(r, out)
    s = summary(r)
    write_atomic(os.path.join(out, "summary.json"), json.dumps(s, indent=2))
    mc, mb = r.metrics["controller"], r.metrics["baseline"]
    lines = [f"# legstiff: {r.scenario.name}", "",
             f"Result: **{'PASS' if r.passed else 'FAIL'}** ({sum(c.passed for c in r.claims)}/{len(r.claims)} claims)",
             "", "| claim | result | numbers | figure |", "|---|---|---|---|"]
    for c in r.claims:
        fig = f"![]({c.figure})" if c.figure else ""
        lines.append(f"| {c.name} | {'pass' if c.passed else 'FAIL'} | {c.value} | {fig} |")
    lines += ["", "## Setting", "",
              f"- Target r_Df = {np.round(r.target, 5).tolist()} m from r_D0 = {np.round(r.r_D0, 5).tolist()} m, "
              f"pressing {r.scenario.press_force:.4g} N into a plane of stiffness {r.scenario.stiffness:g} N/m.",
              f"- Planner ({r.scenario.backend}): {r.plan.status.name}, cost {r.plan.cost:.5f}, "
              f"{r.plan.iterations} iterations, {r.plan.solve_time * 1e3:.1f} ms; q_f = {np.round(r.plan.q, 4).tolist()}.",
              f"- Controller: {mc['status_counts']}; closure residual <= {mc['max_closure_residual_m']:.2e} m; "
              f"update median {s['timing']['controller_update_us_median']:.2f} us, "
              f"p99 {s['timing']['controller_update_us_p99']:.2f} us.",
              f"- Baseline (24): {mb['status_counts']}; max |f/N| {max(mb['max_abs_friction_ratio'].values()):.3f}, "
              f"min N {min(mb['min_normal_force_N'].values()):.2f} N, "
              f"{mb['contact_violation_samples']} samples flagged for slip or lift-off.",
              f"- Path check before the run ({len(r.path.samples)} reference states over the trajectory): "
              + ("(26) is feasible everywhere." if r.path.feasible else
                 f"{r.path.relaxed} states need relaxed tracking (worst slack {r.path.worst_slack:.3g}) in "
                 + ", ".join(f"[{a:.3f}, {b:.3f}] s" for a, b in r.path.relaxed_intervals)
                 + "; binding: " + ", ".join(sorted({p.binding_family for p in r.path.samples
                                                      if p.binding_family != "none"})) + "."),
              f"- Reference: {r.reference['kind']} over {r.reference['duration_s']:g} s; feet leave their anchors by "
              f"up to {r.reference['max_foot_drift_m']:.3g} m along it; peak plane force "
              f"{mc['plane_force_max_N']:.4g} N for a {r.scenario.press_force:.4g} N target."
              + (f" The task-space reference on the same plan peaks at "
                 f"{r.metrics['task_space']['plane_force_max_N']:.4g} N (fig13)." if "task_space" in r.metrics else ""),
              f"- Simulation: {r.scenario.sim_duration:g} s, RK4 step {r.scenario.sim_step:g} s, control "
              f"{r.scenario.rate:g} Hz, wall {s['timing']['simulation_wall_s'] * 1e3:.1f} ms.",
              *[f"- Model: {n}." for n in r.scenario.model.notes],
              "", "## Figures", ""]
    lines += [f"![{f}]({f})" for f in figs]
    write_atomic(os.path.join(out, "report.md"), "\n".join(lines) + "\n")
    return s
