"""Properties of the loop over states hypothesis draws (derandomized: the same examples every run): whatever the
state, update() returns a status and finite torques within their limits; OPTIMAL solves B^ tau = M^ u + h^_k with
every inequality of (26) holding; RELAXED still holds every inequality; and the plane estimate recovers any plane it
is shown. Each property asserts that the paths it names were reached."""
import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import legstiff  # noqa: E402
from scenes import paper_scene  # noqa: E402

SETTINGS = settings(max_examples=300, deadline=None, derandomize=True,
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
    # Runs after the property (file order): it must have seen both solved paths, or it tested less than it says.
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


@settings(max_examples=60, deadline=None, derandomize=True)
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
