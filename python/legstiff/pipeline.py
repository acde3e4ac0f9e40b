"""The end-to-end pipeline: plan q_f (27), quartic trajectories, closed-loop RK4 simulation with the QP controller
(26) and with the unconstrained baseline (24), then the claims checked on the logs."""
from __future__ import annotations

import threading
from collections import Counter
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional

import numpy as np

from . import _core
from .scenario import Scenario
from .settings import controller_settings, planner_settings  # noqa: F401 (re-exported)
from .timing import Rejected, make_reference, reference_metrics, timed_reference  # noqa: F401 (re-exported)

# Relative slack on the claims, which read the forces of the simulated dynamics at every RK4 step (not the QP's).
FORCE_TOL = 1e-6
RATIO_TOL = 1e-6
# Peak plane force allowed over the target with the task-space reference, whose press never passes the target.
FORCE_OVERSHOOT = 1.05


@dataclass
class Claim:
    name: str
    passed: bool
    value: str
    figure: str = ""


@dataclass
class RunResult:
    scenario: Scenario
    stance: object
    plane: object
    r_D0: np.ndarray
    target: np.ndarray
    plan: object
    trajectory: object
    logs: Dict[str, object]
    path: object
    desired_ee: np.ndarray
    reference: Dict[str, object]
    metrics: Dict[str, dict]
    claims: List[Claim] = field(default_factory=list)
    timing: Dict[str, float] = field(default_factory=dict)
    local_minima: List[dict] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.claims)


# Multi-start: perturbed starts beside q0, their spread on the actuated joints (rad), and the seed.
MULTISTART_STARTS = 1
MULTISTART_SPREAD = 0.2
MULTISTART_SEED = 7


def local_minima(sc: Scenario, stance, plane, target):
    """Solves (27) from q0 and, with multistart, from perturbed starts with both backends. Returns the distinct
    SOLVED minima, cheapest first (each {result, backend, start}), and every attempt."""
    settings = planner_settings(sc, stance, plane)
    plan_target = _core.PlannerTarget(target, sc.orientation, sc.orientation_frame)
    backends = [sc.backend] + ([b for b in ("ipopt", "nlopt") if b != sc.backend] if sc.multistart else [])
    starts = [("q0", sc.q0)]
    if sc.multistart:
        rng = np.random.default_rng(MULTISTART_SEED)
        m = sc.model
        for k in range(MULTISTART_STARTS):
            step = rng.uniform(-MULTISTART_SPREAD, MULTISTART_SPREAD, m.na)  # joints only, on their manifold
            starts.append((f"perturbed {k + 1}", np.array(m.integrate_joints(sc.q0, step))))
    tried = []
    for backend in backends:
        settings.backend = _core.PlannerBackend.Ipopt if backend == "ipopt" else _core.PlannerBackend.NloptSlsqp
        for name, q_start in starts:
            r = _core.plan_final_configuration(sc.model, stance, plane, sc.end_effector, plan_target, q_start,
                                               settings)
            tried.append({"result": r, "backend": backend, "start": name})
    minima = []
    for c in sorted((c for c in tried if c["result"].status == _core.PlannerStatus.SOLVED),
                    key=lambda c: c["result"].cost):
        same = [o for o in minima if abs(o["result"].cost - c["result"].cost) <= 1e-6 * abs(c["result"].cost)
                and np.abs(sc.model.difference(o["result"].q, c["result"].q)).max() <= 1e-4]
        if not same:
            minima.append(c)
    return minima, tried


def _metrics(sc: Scenario, log, target) -> dict:
    feet = sc.feet
    final_ee = log.end_effector[-1]
    violation = (log.lift_off.any(axis=1) | log.slip.any(axis=1)).sum()
    return {
        "final_position_error_m": float(np.linalg.norm(final_ee - target)),
        "plane_force_final_N": float(log.plane_force[-1]),
        "plane_force_max_N": float(log.plane_force.max()),
        # Over every RK4 step, so that the bounds are judged between control samples too.
        "min_normal_force_N": {f: float(log.min_normal_force_step[:, i].min()) for i, f in enumerate(feet)},
        "max_abs_friction_ratio": {f: float(log.max_friction_ratio_step[:, i].max()) for i, f in enumerate(feet)},
        "min_normal_force_at_samples_N": {f: float(log.normal_force[:, i].min()) for i, f in enumerate(feet)},
        "max_abs_torque_Nm": float(np.abs(log.tau).max()),
        # |tau| over its limit: 0 where the torque is 0, inf where a torque passes a zero limit.
        "max_torque_limit_ratio": float(np.divide(np.abs(log.tau), sc.torque_limit,
                                                  out=np.where(np.abs(log.tau) > 0, np.inf, 0.0),
                                                  where=sc.torque_limit > 0).max()),
        "status_counts": {s.name: n for s, n in sorted(Counter(log.controller_statuses).items(),
                                                        key=lambda kv: int(kv[0]))},
        "max_closure_residual_m": float(log.closure_residual.max()),
        "contact_violation_samples": int(violation),
        "samples": int(log.samples),
        # A run that went on past a slip or lift-off (the baseline's) is not COMPLETED either.
        "simulation_status": "CONTACT_LOST" if violation and log.status.name == "COMPLETED" else log.status.name,
        "final_penetration_m": float(log.penetration[-1]),
    }


@dataclass
class Prepared:
    """What runs before any closed loop: the plan (27), the reference to it with its timing, and the path check.
    `scenario` carries the duration chosen when it was 'auto'. Any engine can then track `trajectory`."""

    scenario: Scenario
    stance: object
    plane: object
    r_D0: np.ndarray
    target: np.ndarray
    plan: object
    trajectory: object
    path: object
    duration_search: Optional[list]
    local_minima: List[dict]
    timing: Dict[str, float]


def plan(sc: Scenario, stance=None, plane=None, target=None):
    """Step 1 of `run`: the planner (27), multi-start as the scenario says. Returns the distinct SOLVED minima,
    cheapest first (each {result, backend, start}); raises Rejected when there is none."""
    if stance is None:
        stance, plane, _, target = sc.build()
    minima, tried = local_minima(sc, stance, plane, target)
    if not minima:
        best = min(tried, key=lambda c: max(c["result"].residuals.values()))["result"]
        raise Rejected("planner", f"the planner finds no feasible q_f ({best.status.name}, {len(tried)} starts); "
                       f"violated: {', '.join(best.violated) or 'none named'}",
                       {"status": best.status.name, "violated": list(best.violated)})
    return minima


def reference(sc: Scenario, q_f, stance=None, plane=None, target=None):
    """Step 2: the reference to q_f with its timing (chosen when control.duration is 'auto'), after the path check.
    Returns (the scenario with that duration, the reference, the path report); raises Rejected."""
    if stance is None:
        stance, plane, _, target = sc.build()
    sc_run, traj, path, _ = timed_reference(sc, stance, plane, q_f, target)
    return sc_run, traj, path


def controller(sc: Scenario, stance=None, plane=None, mode: str = "qp", rate: Optional[float] = None):
    """Step 3: the per-loop controller of the scenario ('qp' for (26), 'baseline' for (24)), called at `rate` Hz
    (the scenario's by default). Give it the reference with set_reference(), or call solve() each tick."""
    if stance is None:
        stance, plane, _, _ = sc.build()
    m = _core.ControllerMode.Qp if mode == "qp" else _core.ControllerMode.Baseline
    return _core.Controller(sc.model, stance, plane, controller_settings(sc, m, rate))


def prepare(sc: Scenario, progress: Optional[Callable[[str, float], None]] = None) -> Prepared:
    """Plans q_f (multi-start), builds the timed reference to the cheapest minimum whose path (26) can follow, and
    checks the path. Raises Rejected when no q_f or no timing is feasible."""
    progress = progress or (lambda stage, fraction: None)
    stance, plane, r0, target = sc.build()
    timing = {}

    t0 = time.perf_counter()
    progress("planner", 0.0)
    # The solver reports no fraction while it runs (it releases the GIL): tick an indeterminate bar meanwhile.
    done = threading.Event()
    ticker = threading.Thread(target=lambda: [progress("planner", None) for _ in iter(lambda: done.wait(0.2), True)],
                              daemon=True)
    ticker.start()
    try:
        minima = plan(sc, stance, plane, target)
    finally:
        done.set()
        ticker.join()
    progress("planner", 1.0)
    timing["planner_s"] = time.perf_counter() - t0

    # The cheapest minimum whose path (26) can follow, with its timing; the others are reported.
    t0 = time.perf_counter()
    rejection = None
    for cand in minima:
        try:
            sc_run, traj, path, duration_search = timed_reference(sc, stance, plane, cand["result"].q, target)
            cand["path_feasible"] = True
            break
        except Rejected as e:
            cand["path_feasible"] = False
            rejection = rejection or e
    else:
        raise rejection
    timing["reference_s"] = time.perf_counter() - t0
    result_minima = [{"cost": float(c["result"].cost), "backend": c["backend"], "start": c["start"],
                      "chosen": c is cand, "path_feasible": c.get("path_feasible")} for c in minima]
    return Prepared(sc_run, stance, plane, r0, target, cand["result"], traj, path, duration_search, result_minima,
                    timing)


def run(sc: Scenario, progress: Optional[Callable[[str, float], None]] = None) -> RunResult:
    """Plan, simulate with the QP controller and the baseline, and evaluate the claims."""
    progress = progress or (lambda stage, fraction: None)
    m = sc.model
    prep = prepare(sc, progress)
    sc, stance, plane, r0, target = prep.scenario, prep.stance, prep.plane, prep.r_D0, prep.target
    plan, traj, path, duration_search, timing = prep.plan, prep.trajectory, prep.path, prep.duration_search, prep.timing
    sim_settings = _core.SimulationSettings(duration=sc.sim_duration, time_step=sc.sim_step, control_rate=sc.rate)
    # The baseline (24) goes on past its first slip, as the paper plots it; its status still says CONTACT_LOST.
    base_settings = _core.SimulationSettings(duration=sc.sim_duration, time_step=sc.sim_step, control_rate=sc.rate)
    base_settings.stop_on_contact_loss = False
    logs = {}
    runs = [("controller", _core.ControllerMode.Qp, traj), ("baseline", _core.ControllerMode.Baseline, traj)]
    if sc.trajectory != "task_space":
        # The stance-consistent task-space reference on the same plan, beside the joint-space one.
        runs.append(("task_space", _core.ControllerMode.Qp, make_reference(sc, stance, plane, plan.q, target,
                                                                           "task_space")))
    for label, mode, ref in runs:
        ctrl = _core.Controller(m, stance, plane, controller_settings(sc, mode))
        ctrl.set_reference(ref)
        sim = _core.Simulator(m, stance, plane, base_settings if label == "baseline" else sim_settings)
        t0 = time.perf_counter()
        log = sim.run(sc.q0, np.zeros(m.nv), ctrl, lambda f, label=label: progress("simulation " + label, f))
        timing[f"simulation_{label}_s"] = time.perf_counter() - t0
        logs[label] = log

    # The desired end-effector path: forward kinematics of the desired trajectory at the control samples.
    t = logs["controller"].t
    desired = np.array([m.frame_position(traj.sample(tk, m)[0], sc.end_effector) for tk in t])
    metrics = {label: _metrics(sc, log, target) for label, log in logs.items()}
    reference = reference_metrics(sc, stance, traj, t[t <= sc.trajectory_duration + 1e-12])
    reference["duration_auto"] = duration_search is not None
    if duration_search is not None:
        reference["durations_tried"] = duration_search
    result = RunResult(sc, stance, plane, r0, target, plan, traj, logs, path, desired, reference, metrics,
                       timing=timing, local_minima=prep.local_minima)
    result.claims = claims(result)
    return result


def claims(r: RunResult) -> List[Claim]:
    sc, mc, mb = r.scenario, r.metrics["controller"], r.metrics["baseline"]
    plan = r.plan
    out = [
        Claim("planner finds q_f satisfying every constraint", plan.status == _core.PlannerStatus.SOLVED,
              f"status {plan.status.name}, max violation {max(plan.residuals.values()):.2e}, cost {plan.cost:.4f}",
              "fig5_planner_cost.png"),
        Claim("simulation completes", r.logs["controller"].status == _core.SimulationStatus.COMPLETED,
              r.logs["controller"].status.name),
        Claim("end-effector reaches its target within 1 mm", mc["final_position_error_m"] <= 1e-3,
              f"final error {mc['final_position_error_m'] * 1e3:.4f} mm", "fig8_ee_path.png"),
        Claim("plane force within 2% of the target",
              abs(mc["plane_force_final_N"] - sc.press_force) <= 0.02 * sc.press_force,
              f"{mc['plane_force_final_N']:.4f} N for {sc.press_force:.4g} N", "fig7_ee_y.png"),
        Claim("torques inside their limits", mc["max_torque_limit_ratio"] <= 1.0 + 1e-9,
              f"max |tau| {mc['max_abs_torque_Nm']:.4f} N m, {100 * mc['max_torque_limit_ratio']:.1f}% of its limit",
              "fig9_torques.png"),
        Claim("feet never below N_L (every RK4 step)",
              min(mc["min_normal_force_N"].values()) >= sc.min_normal_force * (1 - FORCE_TOL),
              ", ".join(f"min N_{f} = {v:.3f} N" for f, v in mc["min_normal_force_N"].items())
              + f" (N_L = {sc.min_normal_force:g} N)", "fig10_normal_forces.png"),
        Claim("|f|/N never above zeta (every RK4 step)",
              max(mc["max_abs_friction_ratio"].values()) <= sc.friction_ratio * (1 + RATIO_TOL),
              ", ".join(f"max |f/N|_{f} = {v:.4f}" for f, v in mc["max_abs_friction_ratio"].items())
              + f" (zeta = {sc.friction_ratio:g})", "fig11_friction_ratio.png"),
    ]
    if sc.trajectory == "task_space":
        peak = mc["plane_force_max_N"]
        out.append(Claim(f"plane force never above {FORCE_OVERSHOOT:g} x the target", peak <= FORCE_OVERSHOOT *
                         sc.press_force, f"peak {peak:.4f} N for {sc.press_force:.4g} N", "fig13_plane_force.png"))
    if sc.expect_baseline_slip:
        out.append(Claim("baseline (24) leaves the friction band (the paper: a foot would slip at once)",
                         max(mb["max_abs_friction_ratio"].values()) > sc.friction_ratio,
                         ", ".join(f"max |f/N|_{f} = {v:.3f}" for f, v in mb["max_abs_friction_ratio"].items()),
                         "fig12_baseline_friction_ratio.png"))
    return out


def summary(r: RunResult) -> dict:
    """summary.json: the keys later checks read, plus extras."""
    plan = r.plan
    times = r.logs["controller"].controller_time * 1e6
    return {
        "scenario": r.scenario.name,
        "model_notes": list(r.scenario.model.notes),  # what loading the robot assumed (e.g. unbounded efforts)
        "controller": r.metrics["controller"],
        "baseline": r.metrics["baseline"],
        **({"task_space": r.metrics["task_space"]} if "task_space" in r.metrics else {}),
        "reference": r.reference,
        "planner": {
            "status": plan.status.name,
            "cost": float(plan.cost),
            "max_constraint_violation": float(max(plan.residuals.values())),
            "q_f": [float(x) for x in plan.q],
            "tau_f": [float(x) for x in plan.tau],
            "iterations": int(plan.iterations),
            "solve_time_s": float(plan.solve_time),
            "residuals": {k: float(v) for k, v in plan.residuals.items()},
            "violated": list(plan.violated),
            "cost_history": [float(c) for c in plan.cost_history],
            "local_minima": r.local_minima,
        },
        "timing": {
            "controller_update_us_median": float(np.median(times)),
            "controller_update_us_p99": float(np.percentile(times, 99)),
            "simulation_wall_s": float(r.timing["simulation_controller_s"]),
            "baseline_simulation_wall_s": float(r.timing["simulation_baseline_s"]),
            "planner_wall_s": float(r.timing["planner_s"]),
        },
        "path_check": {
            "samples": len(r.path.samples),
            "feasible": bool(r.path.feasible),
            "relaxed_samples": int(r.path.relaxed),
            "failed_samples": int(r.path.failed),
            "worst_slack": float(r.path.worst_slack),
            "relaxed_intervals_s": [[float(a), float(b)] for a, b in r.path.relaxed_intervals],
            "binding_families": sorted({s.binding_family for s in r.path.samples if s.binding_family != "none"}),
        },
        "target": {"r_D0": [float(x) for x in r.r_D0], "r_Df": [float(x) for x in r.target],
                   "press_force_N": float(r.scenario.press_force)},
        "claims": [{"claim": c.name, "passed": bool(c.passed), "value": c.value} for c in r.claims],
        "passed": bool(r.passed),
    }
