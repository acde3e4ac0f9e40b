"""The planner (27) over targets and settings hypothesis draws (derandomized), on the paper's robot. Whatever it is
asked, it returns one of the documented statuses with finite numbers. A SOLVED answer is checked with Pinocchio
alone, not with the planner's own residuals: the feet on their anchors, the end-effector on the target, static
equilibrium with some contact forces that meet N >= N_min and |f| <= zeta N, the centre of mass inside the margin,
and the torques within their limits. An answer that is not SOLVED names what it violates."""
import numpy as np
import pinocchio as pin
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import legstiff  # noqa: E402
from helpers import derandomized, examples, pinocchio_paper_quadruped  # noqa: E402
from scenes import PAPER_NORMAL, paper_scene  # noqa: E402

SC = paper_scene()
PM = pinocchio_paper_quadruped()
PD = PM.createData()
TANGENT = np.array([-PAPER_NORMAL[1], PAPER_NORMAL[0], 0.0])
N3 = np.r_[PAPER_NORMAL, 0.0]
D0 = SC.model.frame_position(SC.q0, "D")
FEET = SC.stance.frame_names()
STATUSES = {"SOLVED", "INFEASIBLE", "MAX_ITERATIONS", "FAILED"}
reached = {}


def pin_frame(q, name):
    fid = PM.getFrameId(name)
    return pd_placement(q, fid).translation.copy(), pin.getFrameJacobian(PM, PD, fid, pin.LOCAL_WORLD_ALIGNED)[:2]


def pd_placement(q, fid):
    pin.computeJointJacobians(PM, PD, q)
    pin.updateFramePlacements(PM, PD)
    return PD.oMf[fid]


@settings(max_examples=examples(60), deadline=None, derandomize=derandomized(),
          suppress_health_check=[HealthCheck.too_slow])
@given(slide=st.floats(-0.3, 0.3), depth=st.floats(-0.02, 0.04), zeta=st.floats(0.05, 0.6),
       n_min=st.floats(1.0, 30.0), tau_max=st.floats(4.0, 20.0), margin=st.floats(0.0, 0.12))
def test_every_plan_is_solved_and_true_or_says_what_it_violates(slide, depth, zeta, n_min, tau_max, margin):
    target = D0 + slide * TANGENT - depth * N3
    s = legstiff.PlannerSettings()
    s.friction_ratio, s.min_normal_force, s.stability_margin = zeta, n_min, margin
    s.tau_min, s.tau_max = -tau_max * np.ones(SC.model.na), tau_max * np.ones(SC.model.na)
    r = legstiff.plan_final_configuration(SC.model, SC.stance, SC.plane, "D", legstiff.PlannerTarget(target),
                                          SC.q0, s)
    assert r.status.name in STATUSES
    reached[r.status.name] = reached.get(r.status.name, 0) + 1
    if r.status != legstiff.PlannerStatus.SOLVED:
        assert r.message and (r.violated or r.status.name != "INFEASIBLE"), (r.status, r.message)
        return
    q, tau = np.asarray(r.q), np.asarray(r.tau)
    assert np.isfinite(q).all() and np.isfinite(tau).all()
    assert np.abs(tau).max() <= tau_max + 1e-8
    # Closure and reach, by Pinocchio's kinematics.
    for name, foot in zip(FEET, SC.stance.feet):
        assert np.abs(pin_frame(q, name)[0][:2] - np.asarray(foot.anchor)[:2]).max() <= 1e-6
    r_D, J_D = pin_frame(q, "D")
    assert np.abs(r_D[:2] - target[:2]).max() <= 1e-6
    # Static equilibrium: g(q) - J_D^T f_plane = S^T tau + A^T lambda has a solution lambda, which meets the
    # contact rows. The plane pushes back k times the penetration, along n.
    g = pin.computeGeneralizedGravity(PM, PD, q)
    pen = N3 @ (r_D - np.asarray(SC.plane.point))
    h_k = g + (SC.plane.stiffness * pen * J_D.T @ PAPER_NORMAL if pen < 0 else 0.0)
    A = np.vstack([pin_frame(q, name)[1] for name in FEET])
    rhs = h_k - np.r_[np.zeros(3), tau]
    lam, *_ = np.linalg.lstsq(A.T, rhs, rcond=None)
    assert np.abs(A.T @ lam - rhs).max() <= 1e-6 * (1 + np.abs(rhs).max())
    for i, foot in enumerate(SC.stance.feet):
        n = np.asarray(foot.normal)[:2]
        t = np.array([-n[1], n[0]])
        N, f = n @ lam[2 * i:2 * i + 2], t @ lam[2 * i:2 * i + 2]
        assert N >= n_min - 1e-6 and abs(f) <= zeta * N + 1e-6, (N, f)
    # Static stability: the centre of mass within the feet's interval, shrunk by the margin.
    pin.centerOfMass(PM, PD, q)
    xs = [foot.anchor[0] for foot in SC.stance.feet]
    assert min(xs) + margin - 1e-8 <= PD.com[0][0] <= max(xs) - margin + 1e-8


def test_the_planner_property_reached_both_outcomes():
    # Runs after the property (file order): both a SOLVED plan and a refused one must have been checked.
    assert reached.get("SOLVED", 0) >= 10 and sum(v for k, v in reached.items() if k != "SOLVED") >= 5, reached
