"""Properties of the loop over states hypothesis draws (derandomized: the same examples every run): whatever the
state, update() returns a status and finite torques within their limits; OPTIMAL solves B^ tau = M^ u + h^_k with
every inequality of (26) holding; RELAXED still holds every inequality; and the plane estimate recovers any plane it
is shown. On B1+Z1, over random stances (three or four feet), settings and fallbacks as well: OPTIMAL to 1e-9,
RELAXED naming a family, and FAILED giving the documented safe output, the static hold checked against Pinocchio.
Each property asserts that the paths it names were reached. LEGSTIFF_PROPERTY_EXAMPLES sets the examples per
property for a long run."""
import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg import null_space

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import legstiff  # noqa: E402
from helpers import derandomized, examples  # noqa: E402
import helpers  # noqa: E402
from scenes import B1_FEET, b1_stand_q, paper_scene  # noqa: E402

SETTINGS = settings(max_examples=examples(300), deadline=None, derandomize=derandomized(),
                    suppress_health_check=[HealthCheck.too_slow])
reached = {}


def controller(**kw):
    sc = paper_scene(0.01)
    s = legstiff.ControllerSettings()
    for k, v in kw.items():
        setattr(s, k, v)
    return sc, legstiff.Controller(sc.model, sc.stance, sc.plane, s)


SC, CTRL = controller(ee_position_gain=5.0, ee_force_gain=5.0, control_period=1e-3)
NV = SC.model.nv
finite = st.floats(-1.0, 1.0, allow_nan=False)
wild = st.one_of(finite, st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([1e300, -1e300, 1e-300]))


@SETTINGS
@given(dq=st.lists(finite, min_size=NV, max_size=NV), v=st.lists(finite, min_size=NV, max_size=NV),
       reach=st.floats(0.0, 2.0), accel=st.floats(0.0, 300.0), force=st.one_of(st.none(), st.floats(0.0, 100.0)))
def test_every_status_keeps_its_promise(dq, v, reach, accel, force):
    m = SC.model
    q = m.integrate(SC.q0, 0.05 * np.asarray(dq))
    q_des = m.integrate(SC.q0, reach * np.asarray(dq))
    a_des = accel * np.asarray(v)
    pf = None if force is None else force * np.asarray(SC.plane.normal)
    out = CTRL.solve(q, 0.5 * np.asarray(v), q_des, np.zeros(NV), a_des, pf)
    st_name = out.status.name
    reached[st_name] = reached.get(st_name, 0) + 1
    tau = np.asarray(out.tau)
    assert np.isfinite(tau).all()
    assert (tau <= CTRL.tau_max + 1e-6).all() and (tau >= CTRL.tau_min - 1e-6).all()
    if st_name in ("OPTIMAL", "RELAXED"):
        qp, x = CTRL.last_qp(), CTRL.last_qp_solution()
        assert (qp.CI @ x + qp.ci0 >= -1e-6 * (1 + np.abs(qp.ci0))).all()
    if st_name == "OPTIMAL":
        Bhat, rhs = CTRL.projected_actuation, CTRL.projected_rhs
        assert np.abs(Bhat @ tau - rhs).max() <= 1e-8 * (1 + np.abs(rhs).max())


def test_the_status_property_reached_optimal_and_relaxed():
    # It must have seen both solved paths, or it tested less than it says. Under pytest-xdist's worksteal the
    # property may have run on another worker: then it runs here.
    if not reached:
        test_every_status_keeps_its_promise()
    assert reached.get("OPTIMAL", 0) > 10 and reached.get("RELAXED", 0) > 10, reached


@SETTINGS
@given(values=st.lists(wild, min_size=5 * NV + 3, max_size=5 * NV + 3))
def test_no_input_makes_non_finite_or_out_of_limit_torques(values):
    x = np.asarray(values, float)
    q, v, qd, vd, ad = (x[k * NV:(k + 1) * NV] for k in range(5))
    out = CTRL.solve(q, v, qd, vd, ad, x[5 * NV:])
    tau = np.asarray(out.tau)
    assert np.isfinite(tau).all()
    assert (tau <= CTRL.tau_max + 1e-6).all() and (tau >= CTRL.tau_min - 1e-6).all()


@settings(max_examples=examples(60), deadline=None, derandomize=derandomized())
@given(theta=st.floats(-np.pi, np.pi), phi=st.floats(-1.2, 1.2), k=st.floats(100.0, 1e5), d=st.floats(-2.0, 2.0))
def test_plane_estimate_recovers_any_plane(theta, phi, k, d):
    n = np.array([np.cos(phi) * np.cos(theta), np.cos(phi) * np.sin(theta), np.sin(phi)])
    # A prior 3x off in k and 20 degrees off in n.
    n0 = n + 0.35 * np.cross(n, [0.3, -0.5, 0.8])
    n0 /= np.linalg.norm(n0)
    est = legstiff.PlaneEstimator(d * n0, n0, k / 3.0)
    rng = np.random.default_rng(0)
    t1 = np.cross(n, [1.0, 0, 0]) if abs(n[0]) < 0.9 else np.cross(n, [0, 1.0, 0])
    t1 /= np.linalg.norm(t1)
    for _ in range(300):
        r = (d - rng.uniform(1e-3, 2e-2)) * n + rng.uniform(-0.05, 0.05) * t1
        est.update(r, n * k * (d - n @ r))
    assert est.ready
    assert abs(est.stiffness / k - 1) < 1e-3
    assert np.linalg.norm(np.asarray(est.normal) - n) < 1e-5  # the low-pass: 0.95^300 of the prior's 20 degrees


# B1+Z1 with random stances (three or four feet), settings, fallbacks and states; limits low enough, or normal
# forces high enough, that every status is reached.
B1_MODEL = legstiff.Model.from_urdf(helpers.b1_z1_urdf(), floating_base="spatial")
B1_Q0 = b1_stand_q(B1_MODEL)
B1_PIN = pin.buildModelFromUrdf(helpers.b1_z1_urdf(), pin.JointModelFreeFlyer())
b1_reached = {}


def static_hold(q, v, names, plane):
    """The documented StaticHold torques, by Pinocchio alone: the least-norm tau that holds the robot still against
    h_k with some contact forces, S^T tau + A^T lambda = h_k, i.e. N^T S^T tau = N^T h_k over a basis N of null(A)."""
    pd = B1_PIN.createData()
    h = pin.nonLinearEffects(B1_PIN, pd, q, v)
    pin.computeJointJacobians(B1_PIN, pd, q)
    pin.updateFramePlacements(B1_PIN, pd)

    def jac(n):
        return pin.getFrameJacobian(B1_PIN, pd, B1_PIN.getFrameId(n), pin.LOCAL_WORLD_ALIGNED)[:3]

    r_ee = pd.oMf[B1_PIN.getFrameId(plane.frame_name)].translation
    pen = np.asarray(plane.normal) @ (r_ee - np.asarray(plane.point))
    if pen < 0:  # the plane pushes back along n, k times the penetration
        h = h + plane.stiffness * pen * jac(plane.frame_name).T @ np.asarray(plane.normal)
    N = null_space(np.vstack([jac(n) for n in names]))
    S_T = np.vstack([np.zeros((6, B1_MODEL.na)), np.eye(B1_MODEL.na)])
    return np.linalg.pinv(N.T @ S_T) @ (N.T @ h)


@settings(max_examples=examples(120), deadline=None, derandomize=derandomized(),
          suppress_health_check=[HealthCheck.too_slow])
@given(drop=st.sampled_from([None, None, None, 0, 1, 2, 3]), zeta=st.floats(0.1, 0.8),
       n_min=st.sampled_from([0.0, 5.0, 20.0, 400.0]), limit=st.sampled_from([1e-3, 0.3, 1.0, 1.0, 1.0]),
       hold=st.booleans(), depth=st.floats(-0.02, 0.02), dq=st.lists(finite, min_size=25, max_size=25),
       accel=st.sampled_from([0.0, 1.0, 300.0]))
def test_b1_z1_every_status_keeps_its_promise(drop, zeta, n_min, limit, hold, depth, dq, accel):
    m = B1_MODEL
    feet = [f for k, f in enumerate(B1_FEET) if k != drop]
    stance = legstiff.Stance.at_configuration(m, B1_Q0, feet)
    n = np.array([-1.0, 0.2, 0.1]) / np.linalg.norm([-1.0, 0.2, 0.1])
    plane = legstiff.CompliantPlane(m, "gripperMover", m.frame_position(B1_Q0, "gripperMover") + depth * n, n, 1000.0)
    s = legstiff.ControllerSettings()
    s.friction_ratio, s.min_normal_force = zeta, n_min
    effort = np.array(m.effort_limit)[6:]
    s.tau_min, s.tau_max = -limit * effort, limit * effort
    s.fallback = legstiff.Fallback.StaticHold if hold else legstiff.Fallback.Zero
    ctrl = legstiff.Controller(m, stance, plane, s)
    dq = np.asarray(dq)
    q, v = m.integrate(B1_Q0, 0.002 * dq), 0.02 * dq[::-1]
    out = ctrl.solve(q, v, B1_Q0, np.zeros(m.nv), accel * dq)
    name = out.status.name
    b1_reached[name] = b1_reached.get(name, 0) + 1
    tau = np.asarray(out.tau)
    assert name in ("OPTIMAL", "RELAXED", "FAILED"), name  # INVALID_INPUT needs a bad input; none is drawn
    assert np.isfinite(tau).all()
    assert (tau <= ctrl.tau_max + 1e-6).all() and (tau >= ctrl.tau_min - 1e-6).all()
    if name == "OPTIMAL":
        qp, x = ctrl.last_qp(), ctrl.last_qp_solution()
        assert (qp.CI @ x + qp.ci0 >= -1e-9 * (1 + np.abs(qp.ci0))).all()
        Bhat, rhs = ctrl.projected_actuation, ctrl.projected_rhs
        assert np.abs(Bhat @ tau - rhs).max() <= 1e-9 * (1 + np.abs(rhs).max())
    elif name == "RELAXED":
        assert out.diagnostics.binding_family != "none" and out.diagnostics.slack_norm > 0
    elif not hold:
        assert not tau.any()  # Fallback.Zero
    else:
        # StaticHold: the least-norm holding torques, clipped to the limits.
        expected = np.clip(static_hold(q, v, feet, plane), ctrl.tau_min, ctrl.tau_max)
        clipped = np.abs(expected - static_hold(q, v, feet, plane)).max() > 0
        b1_reached["hold clipped" if clipped else "hold unclipped"] = b1_reached.get(
            "hold clipped" if clipped else "hold unclipped", 0) + 1
        assert np.abs(tau - expected).max() <= 1e-8 * (1 + np.abs(expected).max())


def test_b1_z1_status_property_reached_every_status():
    if not b1_reached:  # the property ran on another pytest-xdist worker: run it here
        test_b1_z1_every_status_keeps_its_promise()
    assert all(b1_reached.get(k, 0) >= 5 for k in ("OPTIMAL", "RELAXED", "FAILED", "hold clipped")), b1_reached
