"""The end-to-end pipeline: plan q_f (27), quartic trajectories, closed-loop RK4 simulation with the QP controller
(26) and with the unconstrained baseline (24), then the claims checked on the logs."""
from __future__ import annotations

import copy
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional

import numpy as np

from . import _core
from .scenario import Scenario

# Relative slack on the claims, which read the forces of the simulated dynamics at every RK4 step (not the QP's).
FORCE_TOL = 1e-6
RATIO_TOL = 1e-6
# Reference states at which the path check evaluates the QP before the run.
PATH_SAMPLES = 121
# Largest storage step of the task-space reference; the step used divides the control period exactly.
REFERENCE_STEP = 2.5e-4
# Automatic duration: the search range (s), its relative resolution, the margins the path check then keeps
# (relative, on N_L and zeta; and on the torque limits), and the settling time simulated after the motion (s).
AUTO_DURATION_RANGE = (0.2, 8.0)
AUTO_DURATION_RESOLUTION = 0.05
AUTO_BOUND_MARGIN = 0.05
AUTO_TORQUE_MARGIN = 0.05
AUTO_SETTLE = 1.4
# The duration run is the shortest feasible one times this: the closed loop is off the reference by its tracking
# error, and the shortest timing leaves that no room.
AUTO_DURATION_SLACK = 1.3
# Peak plane force allowed over the target with the task-space reference, whose press never passes the target.
FORCE_OVERSHOOT = 1.05


class Rejected(Exception):
    """The scenario is rejected before the closed loop runs: no feasible q_f, or (26) infeasible along the
    reference. `stage` is 'planner' or 'path_check'; the message says why and what to change."""

    def __init__(self, stage: str, reason: str, details: Optional[dict] = None):
        super().__init__(reason)
        self.stage, self.reason, self.details = stage, reason, details or {}


def path_rejection(path, sc: Scenario) -> str:
    """One line: the binding families, the intervals and what to change."""
    families = sorted({s.binding_family for s in path.samples if s.binding_family != "none"}) or ["none"]
    spans = ", ".join(f"[{a:.3f}, {b:.3f}] s" for a, b in path.relaxed_intervals)
    hints = {"friction": "raise limits.friction_ratio, lower task.press_force or lengthen control.duration",
             "normal_force": "lower limits.min_normal_force or task.press_force, or lengthen control.duration",
             "torque_limit": "lengthen control.duration, or lower task.press_force"}
    hint = "; ".join(hints.get(f, "lengthen control.duration") for f in families)
    return (f"QP (26) is infeasible along the reference ({path.relaxed + path.failed} of {len(path.samples)} "
            f"states, worst slack {path.worst_slack:.3g}) in {spans}; binding: {', '.join(families)}. "
            f"To run it: {hint}.")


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


# posture_weight = "auto": this fraction of the torque cost of holding q0 per rad^2 (or m^2) of posture change.
POSTURE_SCALE = 1e-4
# Multi-start: perturbed starts beside q0, their spread on the actuated joints (rad), and the seed.
MULTISTART_STARTS = 1
MULTISTART_SPREAD = 0.2
MULTISTART_SEED = 7


def holding_cost(sc: Scenario, stance, plane) -> float:
    """||tau||^2 of the minimum-norm torques that hold q0 still: the scale of the planner's cost."""
    c = _core.Controller(sc.model, stance, plane, controller_settings(sc, _core.ControllerMode.Baseline))
    z = np.zeros(sc.model.nv)
    tau = c.solve(sc.q0, z, sc.q0, z, z).tau
    return float(tau @ tau)


def planner_settings(sc: Scenario, stance=None, plane=None) -> _core.PlannerSettings:
    s = _core.PlannerSettings()
    s.min_normal_force = sc.min_normal_force
    s.friction_ratio = sc.friction_ratio
    s.friction_facets = sc.friction_facets
    s.stability_margin = sc.stability_margin
    s.tau_min, s.tau_max = -sc.torque_limit, sc.torque_limit
    if sc.posture_weight == "auto":
        if stance is None:
            stance, plane, _, _ = sc.build()
        s.posture_weight = POSTURE_SCALE * holding_cost(sc, stance, plane)
    else:
        s.posture_weight = sc.posture_weight
    s.max_iterations = sc.max_iterations
    if sc.joint_travel != "none":
        # A natural final posture, reached without flipping a limb through a full turn (which wide URDF limits
        # allow): every actuated joint within joint_travel of q0, inside the URDF limits.
        m = sc.model
        lo, hi = np.array(m.lower_position_limit), np.array(m.upper_position_limit)
        act = slice(m.nq - m.na, m.nq)
        lo[act] = np.maximum(lo[act], sc.q0[act] - sc.joint_travel)
        hi[act] = np.minimum(hi[act], sc.q0[act] + sc.joint_travel)
        s.q_min, s.q_max = lo, hi
    s.backend = _core.PlannerBackend.Ipopt if sc.backend == "ipopt" else _core.PlannerBackend.NloptSlsqp
    return s


def controller_settings(sc: Scenario, mode, rate: Optional[float] = None) -> _core.ControllerSettings:
    """The controller for the scenario, called at `rate` (Hz; the scenario's by default)."""
    s = _core.ControllerSettings()
    s.kp, s.kd = sc.kp, sc.kd
    s.min_normal_force = sc.min_normal_force
    s.friction_ratio = sc.friction_ratio
    s.friction_facets = sc.friction_facets
    s.tau_min, s.tau_max = -sc.torque_limit, sc.torque_limit
    s.mode = mode
    s.ee_position_gain, s.ee_force_gain = sc.ee_position_gain, sc.ee_force_gain
    s.estimate_environment = sc.estimate_environment
    s.control_period = 1.0 / (rate or sc.rate)
    return s


def make_reference(sc: Scenario, stance, plane, q_f, target, kind: Optional[str] = None):
    """The reference `run` tracks: on the stance manifold in task space, or the joint-space polynomial."""
    kind = kind or sc.trajectory
    m = sc.model
    if kind == "task_space":
        s = _core.TaskSpaceReferenceSettings()
        s.duration = sc.trajectory_duration
        period = 1.0 / sc.rate
        s.time_step = period / int(np.ceil(period / REFERENCE_STEP - 1e-9))
        return _core.TaskSpaceReference(m, stance, sc.end_effector, sc.q0, q_f, target, plane.normal, s)
    poly = _core.TrajectoryKind.Quartic if kind == "quartic" else _core.TrajectoryKind.Quintic
    return _core.PolynomialTrajectory(m, sc.q0, q_f, sc.trajectory_duration, poly)


def local_minima(sc: Scenario, stance, plane, target):
    """Solves (27) from q0 and, with multistart, from perturbed starts with both backends. Returns the distinct
    SOLVED minima, cheapest first (each {result, backend, start}), and every attempt."""
    settings = planner_settings(sc, stance, plane)
    plan_target = _core.PlannerTarget(target, sc.orientation, sc.orientation_frame)
    backends = [sc.backend] + ([b for b in ("ipopt", "nlopt") if b != sc.backend] if sc.multistart else [])
    starts = [("q0", sc.q0)]
    if sc.multistart:
        rng = np.random.default_rng(MULTISTART_SEED)
        na, nq = sc.model.na, sc.model.nq
        for k in range(MULTISTART_STARTS):
            q = sc.q0.copy()
            q[nq - na:] += rng.uniform(-MULTISTART_SPREAD, MULTISTART_SPREAD, na)
            starts.append((f"perturbed {k + 1}", q))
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


def _with_duration(sc: Scenario, T: float) -> Scenario:
    out = copy.copy(sc)
    out.trajectory_duration = T
    return out


def _timed_reference(sc: Scenario, stance, plane, q_f, target):
    """The reference to q_f with its duration (chosen when 'auto'), after the path check; raises Rejected."""
    duration_search = traj = None
    if sc.trajectory_duration == "auto":
        T, duration_search, traj = choose_duration(sc, stance, plane, q_f, target)
        if T is None:
            longest = make_reference(_with_duration(sc, AUTO_DURATION_RANGE[1]), stance, plane, q_f, target)
            report = _core.check_path(_margined_checker(sc, stance, plane), longest, 0.0, AUTO_DURATION_RANGE[1], PATH_SAMPLES)
            raise Rejected("path_check", f"no feasible timing: (26) stays infeasible along the path up to "
                           f"{AUTO_DURATION_RANGE[1]:g} s; lower task.press_force or relax the limits",
                           {"durations_tried": duration_search,
                            "binding_families": sorted({s.binding_family for s in report.samples
                                                        if s.binding_family != "none"}) or ["velocity_limit"]})
        sc = copy.copy(sc)
        sc.trajectory_duration = T
        sc.sim_duration = max(sc.sim_duration, T + AUTO_SETTLE)
    if traj is None:
        traj = make_reference(sc, stance, plane, q_f, target)
    # Before running: is (26) feasible all along the path, at the reference's states?
    checker = _core.Controller(sc.model, stance, plane, controller_settings(sc, _core.ControllerMode.Qp))
    path = _core.check_path(checker, traj, 0.0, sc.trajectory_duration, PATH_SAMPLES)
    if not path.feasible:
        raise Rejected("path_check", path_rejection(path, sc),
                       {"relaxed_intervals_s": [[float(a), float(b)] for a, b in path.relaxed_intervals],
                        "worst_slack": float(path.worst_slack),
                        "binding_families": sorted({s.binding_family for s in path.samples
                                                    if s.binding_family != "none"})})
    too_fast = velocity_excess(sc, traj, sc.trajectory_duration)
    if too_fast:
        raise Rejected("path_check", f"the reference is faster than a velocity limit: {too_fast}; lengthen "
                       f"control.duration or set it to 'auto'")
    return sc, traj, path, duration_search


def velocity_excess(sc: Scenario, ref, T: float) -> str:
    """The first actuated joint whose reference speed passes its URDF velocity limit, as a message, or ''."""
    m = sc.model
    lim = np.array(m.velocity_limit)[m.nv - m.na:]
    names = m.actuated_joint_names()
    for t in np.linspace(0.0, T, PATH_SAMPLES):
        v = np.abs(ref.sample(float(t))[1][m.nv - m.na:])
        over = np.nonzero(v > lim)[0]
        if over.size:
            j = int(over[0])
            return f"joint '{names[j]}' at {v[j]:.3g} (limit {lim[j]:.3g}) at t = {t:.3f} s"
    return ""


def _margined_checker(sc: Scenario, stance, plane):
    """The controller the duration search checks paths with: margins on N_L, zeta and the torque limits."""
    s = controller_settings(sc, _core.ControllerMode.Qp)
    s.bound_margin = AUTO_BOUND_MARGIN
    s.tau_min, s.tau_max = (1 - AUTO_TORQUE_MARGIN) * s.tau_min, (1 - AUTO_TORQUE_MARGIN) * s.tau_max
    return _core.Controller(sc.model, stance, plane, s)


def choose_duration(sc: Scenario, stance, plane, q_f, target):
    """The shortest duration of the same path (uniform time scaling) for which (26) is feasible at every checked
    state with margins on N_L, zeta and the torque limits; None when none up to the range's end is. Returns
    (duration, [(duration, feasible), ...] tried, the reference at that duration or None)."""
    checker = _margined_checker(sc, stance, plane)
    tried, refs = [], {}

    def feasible(T):
        trial = copy.copy(sc)
        trial.trajectory_duration = T
        ref = refs[T] = make_reference(trial, stance, plane, q_f, target)
        ok = _core.check_path(checker, ref, 0.0, T, PATH_SAMPLES).feasible and not velocity_excess(sc, ref, T)
        tried.append((float(T), bool(ok)))
        return ok

    lo, hi = None, AUTO_DURATION_RANGE[0]
    while not feasible(hi):
        lo, hi = hi, hi * 1.5
        if hi > AUTO_DURATION_RANGE[1]:
            return None, tried, None
    while lo is not None and hi - lo > AUTO_DURATION_RESOLUTION * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    slack = AUTO_DURATION_SLACK * hi
    T = slack if feasible(slack) else hi
    return T, tried, refs[T]


def reference_metrics(sc: Scenario, stance, ref, times) -> dict:
    """How far the reference leaves the stance, measured by the constrained-dynamics code at each time."""
    m = sc.model
    data, cd = _core.Data(m), _core.ContactData(m, stance)
    drift = cv = ca = 0.0
    for t in times:
        q, v, a = ref.sample(float(t))
        _core.compute_constraint_terms(m, data, stance, None, cd, q, v)
        drift = max(drift, float(np.abs(cd.c1).max()))
        cv = max(cv, float(np.abs(cd.A @ v).max()))
        ca = max(ca, float(np.abs(cd.A @ a + cd.dA_v).max()))
    return {"kind": "task_space" if isinstance(ref, _core.TaskSpaceReference) else sc.trajectory,
            "duration_s": float(sc.trajectory_duration), "max_foot_drift_m": drift,
            "max_closure_velocity": cv, "max_closure_acceleration": ca}


def _metrics(sc: Scenario, log, target) -> dict:
    feet = sc.feet
    status_names = {int(s): s.name for s in _core.Status.__members__.values()}
    codes, counts = np.unique(log.controller_status, return_counts=True)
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
        "status_counts": {status_names.get(int(c), str(c)): int(n) for c, n in zip(codes, counts)},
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
    sc_run, traj, path, _ = _timed_reference(sc, stance, plane, q_f, target)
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
            sc_run, traj, path, duration_search = _timed_reference(sc, stance, plane, cand["result"].q, target)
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
