"""The scenario's settings for the planner (27) and the controller (26), in one place for every step and engine."""
from __future__ import annotations

from typing import Optional

import numpy as np

from . import _core
from .scenario import Scenario

# posture_weight = "auto": this fraction of the torque cost of holding q0 per rad^2 (or m^2) of posture change.
POSTURE_SCALE = 1e-4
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
        # allow): every revolute and prismatic joint within joint_travel of q0, inside the URDF limits. A continuous
        # joint's (cos, sin) cannot carry an angle bound as a box, and is left free.
        m = sc.model
        lo, hi = np.array(m.lower_position_limit), np.array(m.upper_position_limit)
        act = [b.idx_q for b in m.bodies[1:] if b.joint_type != _core.JointType.Continuous]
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
