"""The per-loop minimum-effort controller, eqs. (21)-(26)."""
from types import SimpleNamespace

import numpy as np
import osqp
import pytest
import scipy.sparse as sp
from scipy.optimize import linprog

import legstiff
from helpers import random_state
from scenes import b1_scene, paper_scene


def paper_controller(depth=0.0, **settings):
    sc = paper_scene(depth)
    s = legstiff.ControllerSettings()
    for k, v in settings.items():
        setattr(s, k, v)
    return sc, legstiff.Controller(sc.model, sc.stance, sc.plane, s)


def b1_controller(path, **settings):
    sc = b1_scene(path, depth=0.02)
    s = legstiff.ControllerSettings()
    s.friction_ratio = 0.5
    s.min_normal_force = 20.0
    for k, v in settings.items():
        setattr(s, k, v)
    return sc, legstiff.Controller(sc.model, sc.stance, sc.plane, s)


def osqp_solve(qp):
    """The same QP in OSQP's form l <= A x <= u, polished to high accuracy."""
    n = qp.H.shape[0]
    A = sp.csc_matrix(np.vstack([qp.CE, qp.CI]))
    lo = np.r_[-qp.ce0, -qp.ci0]
    hi = np.r_[-qp.ce0, np.full(len(qp.ci0), np.inf)]
    solver = osqp.OSQP()
    solver.setup(P=sp.csc_matrix(qp.H), q=qp.g, A=A, l=lo, u=hi, eps_abs=1e-10, eps_rel=1e-10, max_iter=200000,
                 polishing=True, verbose=False)
    res = solver.solve()
    assert res.info.status_val in (1, 2), res.info.status
    return res.x[:n]


def arm_reach(sc, delta=0.1):
    """A quartic reference moving the last two arm joints by delta over 0.6 s."""
    qf = sc.q0.copy()
    qf[-2:] += delta
    return legstiff.PolynomialTrajectory(sc.model, sc.q0, qf, 0.6)


def recorded_states(sc, controller, n, duration=1.0):
    """(q, v, q_des, v_des, a_des) at n samples of a closed-loop run of the controller on its reference."""
    ref = arm_reach(sc)
    controller.set_reference(ref)
    log = legstiff.Simulator(sc.model, sc.stance, sc.plane, legstiff.SimulationSettings(duration=duration)).run(
        sc.q0, np.zeros(sc.model.nv), controller)
    assert log.status == legstiff.SimulationStatus.COMPLETED
    picks = np.linspace(0, log.samples - 1, n).astype(int)
    return [(log.q[k], log.v[k]) + tuple(ref.sample(log.t[k], sc.model)) for k in picks]


@pytest.mark.parametrize("robot", ["paper", "b1"])
def test_qp_matches_osqp_and_satisfies_constraints(robot, rng, b1_z1_path):
    sc, c = paper_controller() if robot == "paper" else b1_controller(b1_z1_path)
    checked = {"OPTIMAL": 0, "RELAXED": 0, "warm": 0}
    for q, v, qd, vd, ad in recorded_states(sc, c, 40):
        out = c.solve(q, v, qd, vd, ad)
        if out.status not in (legstiff.Status.OPTIMAL, legstiff.Status.RELAXED):
            continue
        checked[out.status.name] += 1
        checked["warm"] += out.diagnostics.warm_started  # answered by the last call's active set
        qp = c.last_qp()
        x = c.last_qp_solution()
        assert np.array_equal(x[:sc.model.na], out.tau)
        x_ref = osqp_solve(qp)
        assert np.abs(x - x_ref).max() < 1e-6 * (1 + np.abs(x_ref).max())  # OSQP's accuracy scales with x
        assert np.abs(qp.CE @ x + qp.ce0).max() < 1e-9 * (1 + np.abs(qp.ce0).max())  # relative to the rows
        assert (qp.CI @ x + qp.ci0).min() > -1e-9
    assert checked["OPTIMAL"] >= 10, checked
    # Perturbed states that the QP cannot track exactly exercise the relaxed problem too, each solved twice: the
    # second time the warm start answers it from the first's active set, and is held to OSQP as well.
    relaxed_warm = 0
    for _ in range(10):
        q, v = random_state(sc.model, rng, sc.q0, spread=0.05)
        for _ in range(2):
            out = c.solve(q, v, sc.q0, np.zeros(sc.model.nv), np.zeros(sc.model.nv))
            if out.status == legstiff.Status.RELAXED:
                qp, x = c.last_qp(), c.last_qp_solution()
                x_ref = osqp_solve(qp)
                assert np.abs(x - x_ref).max() < 1e-6 * (1 + np.abs(x_ref).max())
                assert np.abs(qp.CE @ x + qp.ce0).max() < 1e-9 * (1 + np.abs(qp.ce0).max())
                assert (qp.CI @ x + qp.ci0).min() > -1e-9
                relaxed_warm += out.diagnostics.warm_started
    print(robot, checked, "RELAXED answered warm:", relaxed_warm)
    assert relaxed_warm >= 3
    if robot == "paper":
        assert checked["warm"] >= 10, checked  # B1+Z1's OPTIMAL ticks here are its least-effort candidate, no QP


def test_forward_dynamics_realise_u_and_predicted_forces(rng, b1_z1_path):
    for sc, c in (paper_controller(), b1_controller(b1_z1_path)):
        m = sc.model
        for q, v, qd, vd, ad in recorded_states(sc, c, 10):
            out = c.solve(q, v, qd, vd, ad)
            assert out.status == legstiff.Status.OPTIMAL
            qdd = legstiff.forward_dynamics(m, sc.data, sc.stance, sc.plane, sc.cd, q, v, out.tau,
                                            legstiff.Baumgarte(enabled=False))
            C = c.null_space_basis
            M = m.mass_matrix(q)
            assert np.abs(sc.cd.A @ C).max() < 1e-12
            assert np.abs(C.T @ M @ (qdd - out.u)).max() < 1e-8
            assert np.abs(sc.cd.N - out.normal_force).max() < 1e-8
            assert np.abs(sc.cd.f - out.tangential_force).max() < 1e-8
            assert (out.normal_force >= c.min_normal_force - 1e-9).all()


def test_paper_closed_loop_meets_limits():
    sc, c = paper_controller()
    qf = sc.q0.copy()
    qf[7] += 0.1
    c.set_reference(legstiff.PolynomialTrajectory(sc.model, sc.q0, qf, 0.6))
    log = legstiff.Simulator(sc.model, sc.stance, sc.plane, legstiff.SimulationSettings(duration=1.0)).run(
        sc.q0, np.zeros(9), c)
    assert log.status == legstiff.SimulationStatus.COMPLETED
    assert (log.controller_status == int(legstiff.Status.OPTIMAL)).all()
    assert log.controller_statuses == [legstiff.Status.OPTIMAL] * log.samples
    assert log.normal_force.min() >= 10.0 - 1e-6
    assert np.abs(log.friction_ratio).max() <= 0.2 + 1e-6
    assert np.abs(log.tau).max() <= 10.0 + 1e-9
    assert abs(log.q[-1, 7] - qf[7]) < 1e-3


def test_friction_pyramid_inside_true_cone(rng, b1_z1_path):
    """Maximise the tangential force along random directions under the QP's friction rows: the optimum
    (a pyramid vertex) never leaves the Coulomb cone |f| <= zeta N."""
    for facets in (3, 4, 8):
        sc, c = b1_controller(b1_z1_path, friction_facets=facets)
        q = sc.q0
        c.solve(q, np.zeros(sc.model.nv), q, np.zeros(sc.model.nv), np.zeros(sc.model.nv))
        qp = c.last_qp()
        s, nf = c.num_normal_rows, c.num_friction_rows
        legstiff.compute_contact_maps(sc.model, sc.data, sc.stance, sc.plane, sc.cd, q, np.zeros(sc.model.nv))
        cd = sc.cd
        na = sc.model.na
        rows = slice(0, s + nf)
        for _ in range(10):
            foot = rng.integers(s)
            ang = rng.uniform(0, 2 * np.pi)
            d = np.cos(ang) * cd.tangent_map[2 * foot] + np.sin(ang) * cd.tangent_map[2 * foot + 1]
            res = linprog(-d, A_ub=-qp.CI[rows, :na], b_ub=qp.ci0[rows], bounds=[(-500, 500)] * na, method="highs")
            assert res.status == 0
            tau = res.x
            N = cd.normal_map @ tau + cd.normal_offset
            f = (cd.tangent_map @ tau + cd.tangent_offset).reshape(s, 2)
            zeta = c.friction_ratio
            assert (np.linalg.norm(f, axis=1) <= zeta * N * (1 + 1e-9) + 1e-9).all()
        # And geometrically: random (N, f) accepted by the facets lie inside the cone.
        K = facets
        dirs = np.array([[np.cos(2 * np.pi * k / K), np.sin(2 * np.pi * k / K)] for k in range(K)])
        f = rng.normal(size=(20000, 2)) * 0.3
        accepted = (f @ dirs.T <= 0.5 * np.cos(np.pi / K)).all(axis=1)
        assert accepted.any()
        assert (np.linalg.norm(f[accepted], axis=1) <= 0.5 + 1e-12).all()


@pytest.mark.parametrize("setting,family", [
    ({"min_normal_force": 45.0}, "normal_force"),
    # Pressing 10 N on the tilted plane needs 8.7 N of net ground friction; zeta = 0.01 allows 0.8 N.
    ({"friction_ratio": 0.01, "depth": 0.01}, "friction"),
    ({"tau_min": np.full(6, -1.0), "tau_max": np.full(6, 1.0)}, "torque_limit"),
])
def test_infeasible_gives_relaxed_with_binding_family(setting, family):
    sc, c = paper_controller(**setting)
    out = c.solve(sc.q0, np.zeros(9), sc.q0, np.zeros(9), np.zeros(9))
    assert out.status == legstiff.Status.RELAXED
    assert out.diagnostics.binding_family == family
    assert out.diagnostics.slack_norm > 1e-6
    assert np.isfinite(out.tau).all()
    qp = c.last_qp()
    assert (qp.CI[:, :6] @ out.tau + qp.ci0).min() > -1e-9  # contact and torque limits stay hard


@pytest.mark.parametrize("setting,certified", [
    ({"tau_min": np.full(6, -1.0), "tau_max": np.full(6, 1.0)}, True),  # holding the robot needs more torque
    ({"min_normal_force": 45.0}, False),  # the contact rows bind, the torques alone could track
])
def test_relaxed_is_certified_only_when_no_torque_within_the_limits_tracks(setting, certified):
    """certified_infeasible on a RELAXED tick says that no tau within the limits meets B^ tau = rhs, so (26) was
    not given to a solver. HiGHS (scipy's linprog) on that equality and box must agree, both ways."""
    sc, c = paper_controller(**setting)
    out = c.solve(sc.q0, np.zeros(9), sc.q0, np.zeros(9), np.zeros(9))
    assert out.status == legstiff.Status.RELAXED
    assert out.diagnostics.certified_infeasible == certified
    lp = linprog(np.zeros(6), A_eq=c.projected_actuation, b_eq=c.projected_rhs,
                 bounds=list(zip(c.tau_min, c.tau_max)), method="highs")
    assert lp.status == (2 if certified else 0)  # 2: infeasible, 0: a point was found


def _qp26_has_a_point(c):
    """HiGHS (scipy's linprog) on (26) as posed on c's last update: B^ tau = rhs, the contact and torque rows."""
    qp, na = c.last_qp(), len(c.tau_min)
    lp = linprog(np.zeros(na), A_eq=c.projected_actuation, b_eq=c.projected_rhs, A_ub=-qp.CI[:, :na], b_ub=qp.ci0,
                 bounds=list(zip(c.tau_min, c.tau_max)), method="highs")
    assert lp.status in (0, 2), lp.message  # a point, or a proof that there is none
    return lp.status == 0


def test_the_last_ticks_multipliers_certify_only_what_highs_finds_infeasible():
    """After a RELAXED tick, its multipliers are checked on the next ticks' rows as a Farkas certificate, and
    (26) is then not given to a solver. Along a sweep of desired accelerations across the contact rows' limit:
    each certified tick HiGHS finds infeasible and is within certificate_memory ticks of a RELAXED one, a tick
    that has a point again right after a RELAXED one is not certified, and a controller without the certificate
    gives the same status and torques."""
    scene = paper_scene(0.01)
    weight_share = 0.7 * scene.model.total_mass * 9.81 / scene.stance.size
    settings = dict(friction_ratio=0.5, bound_margin=0.0, min_normal_force=weight_share)
    sc, c = paper_controller(0.01, **settings)
    _, ref = paper_controller(0.01, reuse_certificate=False, **settings)
    rng = np.random.default_rng(62)
    direction = rng.uniform(-1.0, 1.0, 9)
    certified = feasible_after_relaxed = 0
    since_relaxed = 10**6
    last = legstiff.Status.OPTIMAL
    for k in range(80):
        since_relaxed += 1
        a_des = 8.0 * np.sin(2.0 * np.pi * k / 40.0) * direction
        v = 0.01 * rng.uniform(-1.0, 1.0, 9)
        out = c.solve(sc.q0, v, sc.q0, np.zeros(9), a_des)
        out_ref = ref.solve(sc.q0, v, sc.q0, np.zeros(9), a_des)
        assert out.status == out_ref.status, k
        np.testing.assert_allclose(out.tau, out_ref.tau, rtol=0, atol=1e-6 * (1 + np.linalg.norm(out_ref.tau)))
        by_multipliers = out.diagnostics.certified_by_last_multipliers
        has_point = _qp26_has_a_point(c)
        if by_multipliers:
            certified += 1
            assert since_relaxed <= c.settings().certificate_memory, k
            assert not has_point, k
        if last == legstiff.Status.RELAXED and has_point:
            feasible_after_relaxed += 1
            assert not by_multipliers, k
        last = out.status
        if last == legstiff.Status.RELAXED:
            since_relaxed = 0
    assert certified >= 5
    assert feasible_after_relaxed >= 2


def test_impossible_gives_failed_with_static_hold():
    sc, c = paper_controller(min_normal_force=60.0, tau_min=np.full(6, -0.01), tau_max=np.full(6, 0.01))
    out = c.solve(sc.q0, np.zeros(9), sc.q0, np.zeros(9), np.zeros(9))
    assert out.status == legstiff.Status.FAILED
    # Documented safe output: B^+ C^T h_k, clipped to the torque limits.
    legstiff.compute_constraint_terms(sc.model, sc.data, sc.stance, sc.plane, sc.cd, sc.q0, np.zeros(9))
    C, B = c.null_space_basis, c.projected_actuation
    hold = np.linalg.pinv(B) @ (C.T @ sc.cd.bias_with_plane)
    assert np.allclose(out.tau, np.clip(hold, -0.01, 0.01), atol=1e-12)
    zero = paper_controller(min_normal_force=60.0, tau_min=np.full(6, -0.01), tau_max=np.full(6, 0.01),
                            fallback=legstiff.Fallback.Zero)[1]
    assert (zero.solve(sc.q0, np.zeros(9), sc.q0, np.zeros(9), np.zeros(9)).tau == 0).all()


def test_invalid_input_gives_flagged_safe_output():
    sc, c = paper_controller()
    q = sc.q0.copy()
    q[2] = np.nan
    out = c.solve(q, np.zeros(9), sc.q0, np.zeros(9), np.zeros(9))
    assert out.status == legstiff.Status.INVALID_INPUT
    assert (out.tau == 0).all() and np.isfinite(out.normal_force).all()
    out = c.solve(sc.q0, np.zeros(9), sc.q0, np.full(9, np.inf), np.zeros(9))
    assert out.status == legstiff.Status.INVALID_INPUT
    # The next valid call recovers.
    assert c.solve(sc.q0, np.zeros(9), sc.q0, np.zeros(9), np.zeros(9)).status == legstiff.Status.OPTIMAL


def test_baseline_is_the_min_norm_solution_of_eq24(rng):
    sc, c = paper_controller(mode=legstiff.ControllerMode.Baseline)
    q, v = random_state(sc.model, rng, sc.q0, spread=0.05)
    out = c.solve(q, v, sc.q0, np.zeros(9), np.zeros(9))
    assert out.status == legstiff.Status.UNCONSTRAINED
    B, rhs = c.projected_actuation, c.projected_rhs
    assert np.allclose(out.tau, np.linalg.pinv(B) @ rhs, atol=1e-10)
    assert np.abs(B @ out.tau - rhs).max() < 1e-10


class TestBadSettings:
    @pytest.mark.parametrize("field,value,msg", [
        ("kp_joint", np.ones(5), "kp_joint has size 5, expected 6"),
        ("kd", -1.0, r"kd\[0\] = -1.0+ must be finite and >= 0"),
        ("min_normal_force", -1.0, "min_normal_force"),
        ("friction_ratio", 0.0, r"friction_ratio\[0\] = 0.0+ must be finite and > 0"),
        ("tau_min", np.full(6, 20.0), "tau_min > tau_max for joint 'rear_hip'"),
        ("certificate_memory", 0, r"certificate_memory must be >= 1 \(ticks\), got 0"),
        ("friction_facets", 2, None),
    ])
    def test_rejected(self, field, value, msg, b1_z1_path):
        if field == "friction_facets":
            with pytest.raises(ValueError, match="friction_facets must be >= 3"):
                b1_controller(b1_z1_path, friction_facets=2)
            return
        with pytest.raises(ValueError, match=msg):
            paper_controller(**{field: value})


def test_failed_only_when_no_torque_can_hold_the_stance():
    """The margins guard the time between samples; they never turn a stance that can be held into FAILED. N_L* is
    the largest N_L the relaxed QP can meet without margins (found by bisection); just below it the margined QP
    cannot, and the controller drops the margins instead of failing; just above it, FAILED."""
    sc = paper_scene(0.01)
    m = sc.model
    z = np.zeros(m.nv)

    def status(n_l, margin):
        s = legstiff.ControllerSettings()
        s.min_normal_force, s.bound_margin = n_l, margin
        out = legstiff.Controller(m, sc.stance, sc.plane, s).solve(sc.q0, z, sc.q0, z, z)
        return out.status, out.diagnostics.margins_dropped

    lo, hi = 0.0, 200.0
    assert status(lo, 0.0)[0] != legstiff.Status.FAILED and status(hi, 0.0)[0] == legstiff.Status.FAILED
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if status(mid, 0.0)[0] != legstiff.Status.FAILED else (lo, mid)
    n_star = lo
    st, dropped = status(n_star * 0.995, 0.02)  # (1 + 2%) N_L is past N_L*: only the margin makes it infeasible
    assert st == legstiff.Status.RELAXED and dropped
    assert not status(n_star * 0.9, 0.02)[1]  # well inside: the margins hold
    assert status(n_star * 1.001, 0.02)[0] == legstiff.Status.FAILED


def test_objects_built_on_a_model_share_it_and_keep_it_alive():
    """The Controller, Simulator and references hold the very Model they were given (no copy), and keep it after
    the caller lets go of it (the C++ test checks the count of holders); a None model is rejected by name."""
    import gc
    sc = paper_scene(0.005)
    model = legstiff.models.paper_quadruped()  # a second object with the scene's tree: its stance and plane fit
    signature = model.signature
    c = legstiff.Controller(model, sc.stance, sc.plane)
    assert c.model() is model and c.model() is not sc.model
    qf = sc.q0.copy()
    qf[-2:] += 0.05
    c.set_reference(legstiff.PolynomialTrajectory(model, sc.q0, qf, 0.1))
    settings = legstiff.SimulationSettings()
    settings.duration = 0.1
    sim = legstiff.Simulator(model, sc.stance, sc.plane, settings)
    del model
    gc.collect()
    assert c.model().signature == signature and c.model().nq == 9
    log = sim.run(sc.q0, np.zeros(9), c)
    assert log.status == legstiff.SimulationStatus.COMPLETED and np.isfinite(log.tau[:log.samples]).all()
    for make, who in [(lambda: legstiff.Controller(None, sc.stance, sc.plane), "Controller"),
                      (lambda: legstiff.PolynomialTrajectory(None, sc.q0, sc.q0, 1.0), "PolynomialTrajectory")]:
        with pytest.raises(Exception, match=f"{who}: the model is null"):
            make()


def test_time_shifted_reference_is_the_reference_started_later(b1_z1_path):
    """The binding of TimeShiftedReference: its samples are the wrapped reference's at t - start_time, the start
    is held before it, it keeps the wrapped reference's model (a controller of another model rejects it), and a
    None reference is rejected by name."""
    sc = paper_scene(0.005)
    traj = arm_reach(sc)
    shifted = legstiff.TimeShiftedReference(traj, 2.5)
    assert shifted.start_time == 2.5 and isinstance(shifted.reference, legstiff.PolynomialTrajectory)
    moving = 0
    for t in np.linspace(2.0, 3.5, 31):
        for got, want in zip(shifted.sample(t, sc.model), traj.sample(t - 2.5, sc.model)):
            np.testing.assert_array_equal(got, want)
        moving += np.linalg.norm(traj.sample(t - 2.5)[1]) > 1e-3
    assert moving > 5  # the samples crossed the motion
    np.testing.assert_array_equal(shifted.sample(1.0)[0], sc.q0)
    legstiff.Controller(sc.model, sc.stance, sc.plane).set_reference(shifted)
    b1 = b1_scene(b1_z1_path)
    with pytest.raises(ValueError, match="reference"):
        legstiff.Controller(b1.model, b1.stance, b1.plane).set_reference(shifted)
    with pytest.raises(ValueError, match="null"):
        legstiff.TimeShiftedReference(None, 1.0)
    with pytest.raises(ValueError, match="start_time"):
        legstiff.TimeShiftedReference(traj, float("nan"))


def _relaxed_objective_terms(sc, c, q, v):
    """The relaxed QP's objective, formed from forward dynamics alone: qdd(tau) is affine, so G = d qdd / d tau is
    exact from unit torques, and e = G (tau - tau*) is the acceleration error of tau, tau* any torque that tracks
    (B^ tau* = rhs). Returns G, tau* and the mass matrix M."""
    m, na = sc.model, sc.model.na
    fd = lambda tau: legstiff.forward_dynamics(m, sc.data, sc.stance, sc.plane, sc.cd, q, v, tau,
                                               legstiff.Baumgarte(enabled=False))
    base = fd(np.zeros(na))
    G = np.column_stack([fd(np.eye(na)[j]) - base for j in range(na)])
    tau_star = np.linalg.lstsq(c.projected_actuation, c.projected_rhs, rcond=None)[0]
    assert np.abs(c.projected_actuation @ tau_star - c.projected_rhs).max() < 1e-9  # tau* tracks
    M = legstiff.crba(m, legstiff.Data(m), q)
    return G, tau_star, M


@pytest.mark.parametrize("robot", ["paper", "b1"])
def test_relaxed_prices_the_acceleration_error_in_kinetic_energy(robot, b1_z1_path):
    """When (26) is infeasible, RELAXED spends tracking where it moves the least inertia: its torques minimise
    1/2 tau^T W tau + w/2 e^T M e over the contact and torque rows, e the acceleration error the torques leave
    (Gauss's least constraint). Checked against OSQP on that objective formed from forward dynamics alone. The
    residual's plain norm, w/2 |B^ tau - rhs|^2, gives other torques with a larger kinetic error: asserted, so that
    the test tells the two apart."""
    w = 100.0  # a moderate slack weight keeps OSQP's problem well conditioned; the property holds for any w
    if robot == "paper":
        sc, c = paper_controller(min_normal_force=45.0, slack_weight=w)
    else:
        sc, _ = b1_controller(b1_z1_path)
        share = 1.2 * sc.model.total_mass * 9.81 / sc.stance.size  # N_L past the weight per foot binds on the sum
        sc, c = b1_controller(b1_z1_path, min_normal_force=share, slack_weight=w)
    na, nv = sc.model.na, sc.model.nv
    v = 0.01 * np.cos(np.arange(nv))
    out = c.solve(sc.q0, v, sc.q0, np.zeros(nv), np.zeros(nv))
    assert out.status == legstiff.Status.RELAXED and out.diagnostics.binding_family == "normal_force"
    G, tau_star, M = _relaxed_objective_terms(sc, c, sc.q0, v)
    rows = c.last_qp()
    CI, ci0 = rows.CI[:, :na], rows.ci0
    # The same objective in both metrics: tau^T W tau / 2 + w/2 |R (tau - tau*)|^2.
    def solve(R):
        return osqp_solve(SimpleNamespace(H=np.eye(na) + w * R.T @ R, g=-w * R.T @ R @ tau_star,
                                          CE=np.zeros((0, na)), ce0=np.zeros(0), CI=CI, ci0=ci0))
    L = np.linalg.cholesky(M)
    kinetic = lambda tau: 0.5 * tau @ tau + 0.5 * w * (G @ (tau - tau_star)) @ M @ (G @ (tau - tau_star))
    tau_ref = solve(L.T @ G)
    assert np.abs(out.tau - tau_ref).max() < 1e-5 * (1 + np.abs(tau_ref).max())
    assert kinetic(out.tau) <= kinetic(tau_ref) + 1e-9 * (1 + kinetic(tau_ref))
    tau_plain = solve(c.projected_actuation)
    assert np.abs(tau_plain - out.tau).max() > 1e-3
    assert kinetic(tau_plain) > kinetic(out.tau) * (1 + 1e-6)
    # slack_norm is still the torque-sized residual |B^ tau - rhs|.
    r = c.projected_actuation @ out.tau - c.projected_rhs
    assert abs(out.diagnostics.slack_norm - np.linalg.norm(r)) < 1e-9 * (1 + np.linalg.norm(r))


def test_an_unreachable_press_keeps_the_stance():
    """A reference that drives the arm 0.3 rad into the wall asks for more push than the feet's friction can hold.
    RELAXED then gives way on the arm, not on the stance: the run completes with every foot inside its friction
    cone and above N_L, the body stays within a centimetre or two, and the plane force stays at what friction
    holds. Priced as the torque-sized residual, the same run lost a foot's contact 1.13 s after the handoff."""
    sc, c = paper_controller()
    m, q0 = sc.model, sc.q0
    qf = q0.copy()
    qf[8] += 0.05
    qb = qf.copy()
    qb[8] -= 0.03
    qb[-2:] -= 0.3
    sim = lambda duration: legstiff.Simulator(m, sc.stance, sc.plane, legstiff.SimulationSettings(
        duration=duration, control_rate=1000.0, time_step=1e-3))
    c.set_reference(legstiff.PolynomialTrajectory(m, q0, qf, 0.6))
    first = sim(1.0).run(q0, np.zeros(9), c)
    assert first.status == legstiff.SimulationStatus.COMPLETED
    c.set_reference(legstiff.PolynomialTrajectory(m, qf, qb, 0.1))
    log = sim(3.0).run(first.q[-1], first.v[-1], c)
    status = np.asarray(log.controller_status)
    relaxed = int((status == int(legstiff.Status.RELAXED)).sum())
    print("RELAXED ticks", relaxed, "of", len(status), "plane force max", np.max(log.plane_force))
    assert relaxed > 1000  # the press stayed out of reach, and the case was reached
    assert log.status == legstiff.SimulationStatus.COMPLETED and log.samples == 3001
    assert (status == int(legstiff.Status.OPTIMAL)).sum() + relaxed == len(status)  # never FAILED
    N, f = np.asarray(log.normal_force), np.asarray(log.tangential_force)
    assert N.min() >= 10.0 - 1e-6 and (np.abs(f) / N).max() <= 0.2 + 1e-9
    assert np.abs(np.asarray(log.q)[:, :2] - first.q[-1][:2]).max() < 0.02
    assert np.max(log.plane_force) < 25.0


def test_status_watchdog_trips_on_the_tick_each_rule_names():
    """The binding of StatusWatchdog: 50 FAILED ticks in a row trip it on the 50th; FAILED interleaved with RELAXED
    never runs two in a row, and trips it on the 50th FAILED within 200 ticks; bad settings name their field."""
    w = legstiff.StatusWatchdog()
    assert [w.step(legstiff.Status.FAILED) for _ in range(50)] == [False] * 49 + [True]
    assert w.trip == legstiff.WatchdogTrip.UNSAFE_RUN and w.unsafe_run == 50
    w.reset()
    statuses = [legstiff.Status.FAILED if k % 2 == 0 else legstiff.Status.RELAXED for k in range(300)]
    first = next(k for k, s in enumerate(statuses) if w.step(s))
    assert first == 98 and w.trip == legstiff.WatchdogTrip.UNSAFE_SHARE and w.unsafe_in_window == 50
    s = legstiff.StatusWatchdogSettings()
    s.max_unsafe_in_window = 0
    with pytest.raises(ValueError, match="max_unsafe_in_window"):
        legstiff.StatusWatchdog(s)
