"""`legstiff run --engine mujoco`: the same plan and reference as `run`, tracked closed-loop in MuJoCo, and the
claims checked on MuJoCo's measurements (contact forces, slip at the contact, lift-off, plate force).

The [mujoco] table of a scenario sets the engine (defaults below). `stiffness_scale` and `normal_tilt_deg` make
MuJoCo's plate differ from the scenario's, to test the controller on an environment it does not know.
"""
from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field, fields
from typing import Dict, List

import numpy as np

from . import _core, pipeline
from . import mujoco as lm
from .pipeline import Claim
from .report import write_atomic
from .geometry import rotate, tilt_axis
from .scenario import Scenario, ScenarioError
from .urdf_visuals import urdf_visuals

# Claims in MuJoCo (issue "an independent engine"): relative force error at the end, foot slip, the fraction of
# steps with a foot out of contact, and the friction ratio's p99.5 (<= zeta) and maximum (<= zeta + this).
FORCE_TOLERANCE = 0.02
SLIP_LIMIT = 5e-4
OUT_OF_CONTACT_LIMIT = 1e-3
RATIO_MAX_EXCESS = 0.02
# The plate force is judged on its mean over the last FINAL_WINDOW s (the plate rings at its natural frequency).
FINAL_WINDOW = 0.05


@dataclass
class EngineSettings:
    """The [mujoco] table."""

    rate: float = 1000.0          # control rate (Hz): MuJoCo's soft default feet need >= 500 Hz (at 200 Hz B1+Z1's
                                  # QP relaxes on every tick, +29% force); 1 kHz leaves room
    timestep: float = 5e-4        # MuJoCo step (s)
    foot_contact: str = "stiff"   # 'stiff' or 'default' (MuJoCo's own, soft, impedance)
    settle: float = 0.2           # s of holding q0 before the reference starts, for the feet to load
    extra_duration: float = 1.0   # s simulated beyond the scenario's simulation.duration, for the force loop
    stiffness_scale: float = 1.0  # MuJoCo's plate stiffness over the scenario's
    normal_tilt_deg: float = 0.0  # MuJoCo's plate normal tilted this far from the scenario's (degrees)

    @classmethod
    def from_scenario(cls, sc: Scenario) -> "EngineSettings":
        s = cls()
        names = {f.name for f in fields(cls)}
        for k, v in sc.mujoco.items():
            if k not in names:
                raise ScenarioError(f"mujoco.{k} is not a setting; settings are {sorted(names)}")
            setattr(s, k, v)
        steps = 1.0 / (s.rate * s.timestep)
        if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
            raise ScenarioError(f"mujoco.rate {s.rate:g} Hz: the control period must be a whole number of "
                                f"mujoco.timestep = {s.timestep:g} s steps")
        if s.foot_contact not in lm.FOOT_CONTACTS:
            raise ScenarioError(f"mujoco.foot_contact must be one of {sorted(lm.FOOT_CONTACTS)}, "
                                f"got '{s.foot_contact}'")
        return s


@dataclass
class MujocoResult:
    scenario: Scenario
    prepared: pipeline.Prepared
    settings: EngineSettings
    true_plane: object
    logs: Dict[str, lm.MujocoLog]
    metrics: Dict[str, dict]
    dynamics_check: Dict[str, float]
    options: lm.SceneOptions  # how the scenes of this run were built (the video rebuilds one)
    claims: List[Claim] = field(default_factory=list)
    timing: Dict[str, float] = field(default_factory=dict)
    visuals: Dict[str, object] = field(default_factory=dict)  # URDF meshes drawn, and those MuJoCo cannot read

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.claims)


def tilted(n, degrees: float, planar: bool) -> np.ndarray:
    """n rotated by `degrees` about an axis perpendicular to it (the z axis for a planar model)."""
    n = np.asarray(n, float)
    if degrees == 0.0:
        return n
    return rotate(n, tilt_axis(n, planar), math.radians(degrees))


def run(sc: Scenario, progress=None) -> MujocoResult:
    progress = progress or (lambda stage, fraction: None)
    es = EngineSettings.from_scenario(sc)
    prep = pipeline.prepare(sc, progress)
    sc_run, stance, plane = prep.scenario, prep.stance, prep.plane
    m = sc.model
    planar = m.floating_base == _core.FloatingBase.Planar
    true_plane = _core.CompliantPlane(m, sc.end_effector, np.array(plane.point),
                                      tilted(plane.normal, es.normal_tilt_deg, planar),
                                      plane.stiffness * es.stiffness_scale)
    meshes, left_out = urdf_visuals(m, sc.urdf_files)
    options = lm.SceneOptions(timestep=es.timestep, foot_contact=es.foot_contact, visual_meshes=tuple(meshes))
    dyn = lm.check_dynamics(lm.Scene(m, stance, true_plane, options), samples=3)
    duration = sc_run.sim_duration + es.extra_duration
    logs, timing = {}, dict(prep.timing)
    for label, mode in [("controller", _core.ControllerMode.Qp), ("baseline", _core.ControllerMode.Baseline)]:
        scene = lm.Scene(m, stance, true_plane, options)
        ctrl = _core.Controller(m, stance, plane, pipeline.controller_settings(sc_run, mode, es.rate))
        t0 = time.perf_counter()
        logs[label] = lm.simulate(scene, ctrl, prep.trajectory, duration, es.rate, sc.q0, es.settle,
                                  progress=lambda f, label=label: progress("mujoco " + label, f))
        timing[f"mujoco_{label}_s"] = time.perf_counter() - t0
    metrics = {k: measure(log, sc, prep.target) for k, log in logs.items()}
    r = MujocoResult(sc_run, prep, es, true_plane, logs, metrics, dyn, options, timing=timing,
                     visuals={"meshes": len(meshes), "left_out": left_out})
    r.claims = claims(r)
    return r


def measure(log: lm.MujocoLog, sc: Scenario, target) -> dict:
    out = lm.metrics(log, sc.feet, target, sc.press_force)
    if out["steps"] == 0:
        out.update(final_ee_offset_m=[float("nan")] * 3, final_plane_stiffness_N_per_m=float("nan"))
        return out
    window = log.step_t >= log.step_t[-1] - FINAL_WINDOW
    final = float(log.plate_force[window].mean())
    out["plate_force_final_N"] = final
    out["plate_force_error"] = final / sc.press_force - 1.0
    out["final_ee_offset_m"] = [float(x) for x in log.ee_offset[-1]] if len(log.ee_offset) else [0.0, 0.0, 0.0]
    out["final_plane_stiffness_N_per_m"] = float(log.plane_stiffness[-1]) if len(log.plane_stiffness) else 0.0
    return out


def claims(r: MujocoResult) -> List[Claim]:
    sc, mc, mb = r.scenario, r.metrics["controller"], r.metrics["baseline"]
    zeta = sc.friction_ratio
    slip = max(mc["max_foot_slip_m"].values())
    ooc = max(mc["out_of_contact_fraction"].values())
    p995, rmax = max(mc["p995_friction_ratio"].values()), max(mc["max_friction_ratio"].values())
    failed = mc["status_counts"].get("FAILED", 0) + mc["status_counts"].get("INVALID_INPUT", 0)
    tol = FORCE_TOLERANCE if r.settings.stiffness_scale == 1.0 and r.settings.normal_tilt_deg == 0.0 else 0.03
    out = [
        Claim("MuJoCo's M and h equal legstiff's (1e-9)", max(r.dynamics_check.values()) <= 1e-9,
              f"max relative error M {r.dynamics_check['mass_matrix']:.1e}, h {r.dynamics_check['bias_forces']:.1e}"),
        Claim("MuJoCo's simulation stays stable", mc["diverged_at_s"] is None,
              "stable" if mc["diverged_at_s"] is None else f"accelerations non-finite at t = {mc['diverged_at_s']:.4f} s"),
        Claim("every control tick solved (none FAILED)", failed == 0,
              ", ".join(f"{k} {v}" for k, v in mc["status_counts"].items())),
        Claim(f"plate force within {100 * tol:g}% of the target (MuJoCo's contact force)",
              abs(mc["plate_force_error"]) <= tol,
              f"{mc['plate_force_final_N']:.4f} N for {sc.press_force:.4g} N ({100 * mc['plate_force_error']:+.2f}%)",
              "mujoco_plate_force.png"),
        Claim(f"feet slide less than {1e3 * SLIP_LIMIT:g} mm (at the contact point)", slip < SLIP_LIMIT,
              ", ".join(f"{f} {1e3 * v:.3f} mm" for f, v in mc["max_foot_slip_m"].items()), "mujoco_slip.png"),
        Claim(f"no foot out of contact on more than {100 * OUT_OF_CONTACT_LIMIT:g}% of steps",
              ooc <= OUT_OF_CONTACT_LIMIT,
              ", ".join(f"{f} {100 * v:.2f}% (up to {1e6 * mc['max_lift_m'][f]:.1f} um)"
                        for f, v in mc["out_of_contact_fraction"].items()),
              "mujoco_normal_forces.png"),
        Claim(f"|f_t|/N: p99.5 <= zeta, max <= zeta + {RATIO_MAX_EXCESS:g}",
              p995 <= zeta * (1 + 1e-6) and rmax <= zeta + RATIO_MAX_EXCESS,
              f"p99.5 {p995:.4f}, max {rmax:.4f} (zeta = {zeta:g})", "mujoco_friction_ratio.png"),
        Claim("torques inside their limits", len(r.logs["controller"].tau) > 0 and
              bool(np.all(np.abs(r.logs["controller"].tau) <= sc.torque_limit + 1e-9)),
              f"max |tau| {mc['max_abs_torque_Nm']:.3f} N m"),
    ]
    if sc.trajectory == "task_space":
        out.append(Claim(f"plate force never above {pipeline.FORCE_OVERSHOOT:g} x the target",
                         mc["plate_force_max_N"] <= pipeline.FORCE_OVERSHOOT * sc.press_force,
                         f"peak {mc['plate_force_max_N']:.4f} N", "mujoco_plate_force.png"))
    if sc.expect_baseline_slip:
        out.append(Claim("baseline (24) leaves the friction band in MuJoCo",
                         max(mb["max_friction_ratio"].values()) > zeta,
                         ", ".join(f"max |f/N|_{f} = {v:.3f}" for f, v in mb["max_friction_ratio"].items())
                         + ("" if mb["diverged_at_s"] is None else f"; diverged at t = {mb['diverged_at_s']:.3f} s"),
                         "mujoco_friction_ratio.png"))
    return out


def summary(r: MujocoResult) -> dict:
    sc, prep = r.scenario, r.prepared
    return {
        "scenario": sc.name,
        "engine": "mujoco",
        "model_notes": list(sc.model.notes),
        "mujoco": {
            "settings": {f.name: getattr(r.settings, f.name) for f in fields(EngineSettings)},
            "true_plane": {"normal": [float(x) for x in r.true_plane.normal],
                           "stiffness_N_per_m": float(r.true_plane.stiffness)},
            "dynamics_check": r.dynamics_check,
            "visual_meshes": r.visuals,
            "controller": r.metrics["controller"],
            "baseline": r.metrics["baseline"],
            "joint_order": sc.model.joint_names(),
            "velocity_convention": "legstiff v = [v_base (base frame); w; joints]; MuJoCo qvel = [R v_base; w; "
                                   "joints], joints mapped by name",
        },
        "planner": {"status": prep.plan.status.name, "cost": float(prep.plan.cost),
                    "q_f": [float(x) for x in prep.plan.q], "local_minima": prep.local_minima},
        "reference": {"duration_s": float(sc.trajectory_duration), "kind": sc.trajectory},
        "timing": {k: float(v) for k, v in r.timing.items()},
        "claims": [{"claim": c.name, "passed": bool(c.passed), "value": c.value} for c in r.claims],
        "passed": bool(r.passed),
    }


def figures(r: MujocoResult, out: str) -> List[str]:
    from .report import _plt

    plt = _plt()
    sc, log, base = r.scenario, r.logs["controller"], r.logs["baseline"]
    written = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(os.path.join(out, name), dpi=110)
        plt.close(fig)
        written.append(name)

    fig, ax = plt.subplots(figsize=(6.5, 4))
    ax.plot(log.step_t, log.plate_force, label="QP controller")
    ax.plot(base.step_t, base.plate_force, alpha=0.6, label="baseline (24)")
    ax.axhline(sc.press_force, color="k", ls="--", label="target")
    ax.axhspan(sc.press_force * (1 - FORCE_TOLERANCE), sc.press_force * (1 + FORCE_TOLERANCE), color="g", alpha=0.1)
    ax.set(xlabel="t (s)", ylabel="plate force (N)", title="Plate force measured in MuJoCo")
    ax.legend()
    ax.grid(True, alpha=0.3)
    save(fig, "mujoco_plate_force.png")

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, lg, title in [(axes[0], log, "QP controller"), (axes[1], base, "baseline (24)")]:
        for i, f in enumerate(sc.feet):
            ax.plot(lg.step_t, lg.friction_ratio[:, i], lw=0.8, label=f)
        ax.axhline(sc.friction_ratio, color="r", ls=":", label="zeta")
        ax.set(xlabel="t (s)", title=title)
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("|f_t| / N")
    axes[0].legend(fontsize=7)
    save(fig, "mujoco_friction_ratio.png")

    fig, ax = plt.subplots(figsize=(6.5, 4))
    for i, f in enumerate(sc.feet):
        ax.plot(log.step_t, log.normal_force[:, i], lw=0.8, label=f"N_{f}")
    ax.axhline(sc.min_normal_force, color="r", ls=":", label="N_L")
    ax.set(xlabel="t (s)", ylabel="N (N)", title="Foot normal forces in MuJoCo (QP controller)")
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    save(fig, "mujoco_normal_forces.png")

    fig, ax = plt.subplots(figsize=(6.5, 4))
    for i, f in enumerate(sc.feet):
        ax.plot(log.step_t, 1e3 * log.slip[:, i], label=f)
    ax.axhline(1e3 * SLIP_LIMIT, color="r", ls=":", label="limit")
    ax.set(xlabel="t (s)", ylabel="slip (mm)", title="Sliding at the foot contacts (rolling out)")
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    save(fig, "mujoco_slip.png")
    return written


def write_report(r: MujocoResult, out: str) -> dict:
    os.makedirs(out, exist_ok=True)
    written = figures(r, out)
    s = summary(r)
    write_atomic(os.path.join(out, "summary.json"), json.dumps(s, indent=1))
    lines = [f"# legstiff in MuJoCo: {r.scenario.name}", "",
             f"Foot contacts '{r.settings.foot_contact}', control at {r.settings.rate:g} Hz, MuJoCo steps of "
             f"{r.settings.timestep:g} s; plate k = {r.true_plane.stiffness:g} N/m "
             f"(scenario {r.prepared.plane.stiffness:g}), normal tilted {r.settings.normal_tilt_deg:g} deg.", ""]
    for c in r.claims:
        lines.append(f"- **{'PASS' if c.passed else 'FAIL'}** {c.name}: {c.value}")
        if c.figure and c.figure in written:
            lines.append(f"\n  ![{c.figure}]({c.figure})\n")
    write_atomic(os.path.join(out, "report.md"), "\n".join(lines) + "\n")
    return s
