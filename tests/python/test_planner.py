"""The offline final-configuration planner (27) and the polynomial trajectories."""
import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import minimize

import legstiff
from helpers import finite_difference, pinocchio_paper_quadruped, random_state
from scenes import PAPER_NORMAL, b1_scene, paper_scene

L = 0.2
TANGENT = np.array([-0.5, np.sqrt(3) / 2, 0.0])


def paper_problem(backend=legstiff.PlannerBackend.Ipopt):
    sc = paper_scene()
    m = sc.model
    n = np.r_[PAPER_NORMAL, 0.0]
    target = m.frame_position(sc.q0, "D") + 0.05 * TANGENT - 0.01 * n
    s = legstiff.PlannerSettings()
    s.stability_margin = 2 * L / 3  # feet at +-l: the paper's interval [-l/3, l/3]
    s.backend = backend
    return sc, target, s


def b1_problem(path, backend=legstiff.PlannerBackend.Ipopt):
    sc = b1_scene(path)
    m = sc.model
    ee = sc.plane.frame_name
    n = sc.plane.normal
    t = np.cross(n, [0.0, 0.0, 1.0])
    t /= np.linalg.norm(t)
    target = m.frame_position(sc.q0, ee) + 0.05 * t - 0.02 * n
    s = legstiff.PlannerSettings()
    s.stability_margin, s.friction_ratio, s.min_normal_force, s.posture_weight = 0.05, 0.5, 20.0, 1.0
    s.backend = backend
    return sc, target, s


@pytest.fixture(scope="module")
def paper_results():
    out = {}
    for be in (legstiff.PlannerBackend.Ipopt, legstiff.PlannerBackend.NloptSlsqp):
        sc, target, s = paper_problem(be)
        out[be.name] = legstiff.plan_final_configuration(sc.model, sc.stance, sc.plane, "D",
                                                         legstiff.PlannerTarget(target), sc.q0, s)
    return out


def test_paper_final_configuration(paper_results):
    sc, target, _ = paper_problem()
    for name, r in paper_results.items():
        assert r.status == legstiff.PlannerStatus.SOLVED, (name, r.message)
        assert max(r.residuals.values()) <= 1e-8, r.residuals
        assert np.abs(r.end_effector[:2] - target[:2]).max() < 1e-6
        assert np.allclose(target[:2], [0.05830, 0.60361], atol=1e-5)
        assert -L / 3 - 1e-9 <= r.center_of_mass[0] <= L / 3 + 1e-9
        assert np.abs(r.tau).max() <= 10.0 + 1e-9
        assert (r.normal_force >= 10.0 - 1e-8).all()
        assert (np.abs(r.tangential_force) <= 0.2 * r.normal_force + 1e-8).all()
        # Legs almost straight: the body rises to about 0.40 m (docs/paper_example.md).
        assert 0.38 < r.q[1] < 0.41
        assert len(r.cost_history) >= 2 and r.cost_history[-1] == pytest.approx(r.cost, rel=1e-6)
    costs = [r.cost for r in paper_results.values()]
    assert max(costs) <= 1.01 * min(costs)


def test_scipy_slsqp_finds_nothing_better(paper_results):
    """An independent SLSQP (SciPy, finite-difference gradients) on (27) built from the Python API."""
    sc, target, _ = paper_problem()
    m, st, pl = sc.model, sc.stance, sc.plane
    anchors = np.array([f.anchor[:2] for f in st.feet])
    nq, na = m.nq, m.na
    frames = st.frame_names()

    def unpack(x):
        return x[:nq], x[nq:nq + na], x[nq + na:].reshape(2, 2)

    def h_k(q):
        h = m.gravity_torques(q)
        r = m.frame_position(q, "D")
        s = pl.penetration(r)
        if s < 0:
            h = h + pl.stiffness * s * m.frame_jacobian(q, "D").T @ pl.normal
        return h

    def equilibrium(x):
        q, tau, lam = unpack(x)
        A = np.vstack([m.frame_jacobian(q, f)[:2] for f in frames])
        return np.r_[np.zeros(3), tau] + A.T @ lam.ravel() - h_k(q)

    def closure(x):
        q = unpack(x)[0]
        return np.concatenate([m.frame_position(q, f)[:2] - a for f, a in zip(frames, anchors)])

    def reach(x):
        return m.frame_position(unpack(x)[0], "D")[:2] - target[:2]

    def contact(x):
        lam = unpack(x)[2]
        f, N = lam[:, 0], lam[:, 1]
        return np.r_[N - 10.0, 0.2 * N - f, 0.2 * N + f]

    def stability(x):
        c = m.center_of_mass(unpack(x)[0])[0]
        return np.r_[L / 3 - c, c + L / 3]

    r_ref = paper_results["Ipopt"]
    x0 = np.r_[sc.q0, np.zeros(na), np.tile([0.0, 40.0], 2)]
    cons = [{"type": "eq", "fun": equilibrium}, {"type": "eq", "fun": closure}, {"type": "eq", "fun": reach},
            {"type": "ineq", "fun": contact}, {"type": "ineq", "fun": stability}]
    bounds = [(None, None)] * nq + [(-10, 10)] * na + [(None, None)] * 4
    res = minimize(lambda x: unpack(x)[1] @ unpack(x)[1], x0, method="SLSQP", constraints=cons, bounds=bounds,
                   options={"maxiter": 500, "ftol": 1e-12})
    feasible = max(np.abs(equilibrium(res.x)).max(), np.abs(closure(res.x)).max(), np.abs(reach(res.x)).max()) < 1e-6
    feasible = feasible and contact(res.x).min() > -1e-6 and stability(res.x).min() > -1e-6
    assert feasible, res.message  # a reference that did not converge would prove nothing
    assert res.fun >= 0.99 * r_ref.cost, (res.fun, r_ref.cost)


def test_b1_z1_final_configuration(b1_z1_path):
    results = {}
    for be in (legstiff.PlannerBackend.Ipopt, legstiff.PlannerBackend.NloptSlsqp):
        sc, target, s = b1_problem(b1_z1_path, be)
        r = legstiff.plan_final_configuration(sc.model, sc.stance, sc.plane, sc.plane.frame_name,
                                              legstiff.PlannerTarget(target), sc.q0, s)
        assert r.status == legstiff.PlannerStatus.SOLVED, (be, r.message, r.violated)
        assert max(r.residuals.values()) <= 1e-8
        assert np.abs(r.end_effector - target).max() < 1e-6
        assert np.linalg.norm(r.q[3:7]) == pytest.approx(1.0, abs=1e-12)
        effort = sc.model.effort_limit[6:]
        assert (np.abs(r.tau) <= effort + 1e-9).all()
        assert (r.normal_force >= 20.0 - 1e-8).all()
        # Pressing 20 N: the plane force in the solution.
        assert sc.plane.force(r.end_effector) == pytest.approx(20.0, rel=1e-6)
        results[be.name] = r
    costs = [r.cost for r in results.values()]
    assert max(costs) <= 1.01 * min(costs), costs


def test_unreachable_target_is_an_infeasible_result():
    sc, target, s = paper_problem()
    r = legstiff.plan_final_configuration(sc.model, sc.stance, sc.plane, "D",
                                          legstiff.PlannerTarget(target + np.array([0.0, 1.0, 0.0])), sc.q0, s)
    assert r.status == legstiff.PlannerStatus.INFEASIBLE
    assert r.violated, r.residuals
    s.tau_min, s.tau_max = np.full(6, -0.05), np.full(6, 0.05)
    r = legstiff.plan_final_configuration(sc.model, sc.stance, sc.plane, "D", legstiff.PlannerTarget(target), sc.q0, s)
    assert r.status == legstiff.PlannerStatus.INFEASIBLE and r.violated


def test_static_force_jacobian_against_pinocchio_gravity_derivatives(rng, b1_z1_path):
    """The planner's finite-difference equilibrium derivative, against Pinocchio's analytic dg/dq."""
    sc = paper_scene()
    pm = pinocchio_paper_quadruped()
    pd = pm.createData()
    for _ in range(5):
        q, _ = random_state(sc.model, rng, sc.q0, spread=0.3)
        J = legstiff.static_force_jacobian(sc.model, sc.stance, None, q, np.zeros(4))
        assert np.abs(J + pin.computeGeneralizedGravityDerivatives(pm, pd, q)).max() < 1e-7
    b1 = b1_scene(b1_z1_path)
    m = b1.model
    pm = pin.buildModelFromUrdf(b1_z1_path, pin.JointModelFreeFlyer())
    pd = pm.createData()
    for _ in range(3):
        q, _ = random_state(m, rng, b1.q0, spread=0.3)
        J = legstiff.static_force_jacobian(m, b1.stance, None, q, np.zeros(12))
        dg = pin.computeGeneralizedGravityDerivatives(pm, pd, q)
        # Raw-coordinate derivative along the tangent direction dv: J dq_raw = -dg/dv dv.
        for k in range(m.nv):
            dv = np.zeros(m.nv)
            dv[k] = 1.0
            dq_raw = finite_difference(lambda t: m.integrate(q, t[0] * dv), np.zeros(1))[:, 0]
            assert np.abs(J @ dq_raw + dg[:, k]).max() < 1e-6


class TestBadInput:
    def test_nan_target(self):
        sc, target, s = paper_problem()
        with pytest.raises(ValueError, match="target position contains NaN"):
            legstiff.plan_final_configuration(sc.model, sc.stance, sc.plane, "D",
                                              legstiff.PlannerTarget([np.nan, 0.5]), sc.q0, s)

    def test_joint_limits_min_above_max(self):
        sc, target, s = paper_problem()
        s.q_min, s.q_max = np.full(9, 1.0), np.full(9, -1.0)
        with pytest.raises(ValueError, match=r"joint limits have min > max at q\[0\] \(the floating base\): "
                                             r"q_min 1\.0+ > q_max -1\.0+"):
            legstiff.plan_final_configuration(sc.model, sc.stance, sc.plane, "D", legstiff.PlannerTarget(target),
                                              sc.q0, s)

    def test_joint_limits_min_above_max_names_the_joint(self):
        sc, target, s = paper_problem()
        body = next(b for b in sc.model.bodies if b.idx_q == 4)  # a joint's coordinate, past the planar base's 3
        lo, hi = np.array(sc.model.lower_position_limit), np.array(sc.model.upper_position_limit)
        lo[4], hi[4] = 0.5, 0.25
        s.q_min, s.q_max = lo, hi
        with pytest.raises(ValueError, match=rf"min > max at q\[4\] \(joint '{body.joint_name}'\): q_min 0\.5"):
            legstiff.plan_final_configuration(sc.model, sc.stance, sc.plane, "D", legstiff.PlannerTarget(target),
                                              sc.q0, s)

    def test_no_feet(self):
        with pytest.raises(ValueError, match="stance has no feet"):
            legstiff.Stance(legstiff.models.paper_quadruped(), [])

    def test_orientation_without_frame(self):
        sc, target, s = paper_problem()
        with pytest.raises(ValueError, match="orientation target needs orientation_frame"):
            legstiff.plan_final_configuration(sc.model, sc.stance, sc.plane, "D",
                                              legstiff.PlannerTarget(target, np.eye(3)), sc.q0, s)


@pytest.mark.parametrize("kind", [legstiff.TrajectoryKind.Quartic, legstiff.TrajectoryKind.Quintic])
def test_trajectory_boundary_conditions_and_derivatives(kind, rng, b1_z1_path):
    for m, qa in ((legstiff.models.paper_quadruped(), legstiff.models.paper_quadruped_q0()),
                  (b1_scene(b1_z1_path).model, b1_scene(b1_z1_path).q0)):
        q0, _ = random_state(m, rng, qa, spread=0.2)
        qf, _ = random_state(m, rng, qa, spread=0.2)
        T = 0.6
        traj = legstiff.PolynomialTrajectory(m, q0, qf, T, kind)
        qs, vs, as_ = traj.sample(0.0, m)
        assert np.abs(qs - q0).max() < 1e-12 and np.abs(vs).max() < 1e-12
        if kind == legstiff.TrajectoryKind.Quintic:
            assert np.abs(as_).max() < 1e-12
        qe, ve, ae = traj.sample(T, m)
        assert np.abs(qe - qf).max() < 1e-12 and np.abs(ve).max() < 1e-12 and np.abs(ae).max() < 1e-12
        after = traj.sample(T + 1.0, m)
        assert np.abs(after[0] - qf).max() < 1e-12 and np.abs(after[1]).max() == 0.0
        for t in (0.1, 0.3, 0.45):
            q, v, a = traj.sample(t, m)
            dq = finite_difference(lambda x: m.difference(q, traj.sample(x[0], m)[0]), np.array([t]))[:, 0]
            dv = finite_difference(lambda x: traj.sample(x[0], m)[1], np.array([t]))[:, 0]
            assert np.abs(dq - v).max() < 1e-6 and np.abs(dv - a).max() < 1e-5
        if m.floating_base == legstiff.FloatingBase.Spatial:
            mid = traj.sample(0.3, m)[0]
            assert np.linalg.norm(mid[3:7]) == pytest.approx(1.0, abs=1e-12)


def test_trajectory_rejects_bad_input():
    m = legstiff.models.paper_quadruped()
    q0 = legstiff.models.paper_quadruped_q0()
    with pytest.raises(ValueError, match="duration must be positive"):
        legstiff.PolynomialTrajectory(m, q0, q0, 0.0)


def test_path_check_names_where_relaxed_tracking_is_needed():
    sc = paper_scene()
    c = legstiff.Controller(sc.model, sc.stance, sc.plane, legstiff.ControllerSettings())
    qf = sc.q0.copy()
    qf[7:] += [0.2, -0.3]
    slow = legstiff.check_path(c, legstiff.PolynomialTrajectory(sc.model, sc.q0, qf, 0.6), 0.0, 0.6, 61)
    assert slow.feasible and slow.worst_slack == 0.0 and len(slow.samples) == 61
    fast = legstiff.check_path(c, legstiff.PolynomialTrajectory(sc.model, sc.q0, qf, 0.05), 0.0, 0.05, 61)
    assert not fast.feasible and fast.relaxed > 0 and fast.worst_slack > 0
    relaxed = [s for s in fast.samples if s.status == legstiff.Status.RELAXED]
    assert all(s.slack_norm > 0 and s.binding_family in ("normal_force", "friction", "torque_limit") for s in relaxed)
    # Each reported interval starts and ends on relaxed samples.
    times = {s.t for s in relaxed}
    assert all(a in times and b in times for a, b in fast.relaxed_intervals)
    with pytest.raises(ValueError, match="at least 2 samples"):
        legstiff.check_path(c, legstiff.PolynomialTrajectory(sc.model, sc.q0, qf, 0.6), 0.0, 0.6, 1)
