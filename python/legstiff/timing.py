"""The reference `run` tracks and its timing: the task-space or polynomial reference to q_f, the path check of (26)
along it, and the automatic duration (the shortest uniform time scaling (26) can follow, with margins)."""
from __future__ import annotations

import copy
from typing import Optional

import numpy as np

from . import _core
from .scenario import Scenario
from .settings import controller_settings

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


def _with_duration(sc: Scenario, T: float) -> Scenario:
    out = copy.copy(sc)
    out.trajectory_duration = T
    return out


def timed_reference(sc: Scenario, stance, plane, q_f, target):
    """The reference to q_f with its duration (chosen when 'auto'), after the path check; raises Rejected."""
    duration_search = traj = None
    if sc.trajectory_duration == "auto":
        T, duration_search, traj = choose_duration(sc, stance, plane, q_f, target)
        if T is None:
            longest = make_reference(_with_duration(sc, AUTO_DURATION_RANGE[1]), stance, plane, q_f, target)
            report = _core.check_path(margined_checker(sc, stance, plane), longest, 0.0, AUTO_DURATION_RANGE[1], PATH_SAMPLES)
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


def margined_checker(sc: Scenario, stance, plane):
    """The controller the duration search checks paths with: margins on N_L, zeta and the torque limits."""
    s = controller_settings(sc, _core.ControllerMode.Qp)
    s.bound_margin = AUTO_BOUND_MARGIN
    s.tau_min, s.tau_max = (1 - AUTO_TORQUE_MARGIN) * s.tau_min, (1 - AUTO_TORQUE_MARGIN) * s.tau_max
    return _core.Controller(sc.model, stance, plane, s)


def choose_duration(sc: Scenario, stance, plane, q_f, target):
    """The shortest duration of the same path (uniform time scaling) for which (26) is feasible at every checked
    state with margins on N_L, zeta and the torque limits; None when none up to the range's end is. Returns
    (duration, [(duration, feasible), ...] tried, the reference at that duration or None)."""
    checker = margined_checker(sc, stance, plane)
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
        drift = max(drift, float(np.abs(cd.closure_residual).max()))
        cv = max(cv, float(np.abs(cd.A @ v).max()))
        ca = max(ca, float(np.abs(cd.A @ a + cd.contact_bias_acceleration).max()))
    return {"kind": "task_space" if isinstance(ref, _core.TaskSpaceReference) else sc.trajectory,
            "duration_s": float(sc.trajectory_duration), "max_foot_drift_m": drift,
            "max_closure_velocity": cv, "max_closure_acceleration": ca}
