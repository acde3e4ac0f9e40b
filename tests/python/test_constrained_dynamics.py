"""Stance contacts, the compliant plane, the contact maps (14)-(15) and the RK4 simulator."""
import numpy as np
import pytest

import legstiff
from helpers import random_state
from scenes import b1_scene, paper_scene

G = 9.81


@pytest.fixture(params=["paper", "b1"])
def scene(request, b1_z1_path):
    return paper_scene(depth=0.01) if request.param == "paper" else b1_scene(b1_z1_path, depth=0.01)


def kkt_solve(M, A, rhs_dyn, rhs_con):
    n, k = M.shape[0], A.shape[0]
    K = np.block([[M, -A.T], [A, np.zeros((k, k))]])
    sol = np.linalg.solve(K, np.r_[rhs_dyn, rhs_con])
    return sol[:n], sol[n:]


def test_lambda_of_eq14_equals_kkt_multipliers(scene, rng):
    m, st, pl, d, cd = scene.model, scene.stance, scene.plane, scene.data, scene.cd
    B = scene.selector
    for _ in range(30):
        q, v = random_state(m, rng, scene.q0, spread=0.2)
        tau = rng.normal(size=m.na) * 5
        legstiff.compute_contact_maps(m, d, st, pl, cd, q, v)
        lam14 = cd.force_from_torque @ tau + cd.force_bias
        qdd_ref, lam_ref = kkt_solve(m.mass_matrix(q), cd.A, B @ tau - cd.bias_with_plane, -cd.contact_bias_acceleration)
        qdd = legstiff.forward_dynamics(m, d, st, pl, cd, q, v, tau, legstiff.Baumgarte(enabled=False))
        scale = max(1.0, np.abs(lam_ref).max())
        assert np.abs(lam14 - lam_ref).max() < 1e-9 * scale
        assert np.abs(cd.lambda_ - lam_ref).max() < 1e-9 * scale
        assert np.abs(qdd - qdd_ref).max() < 1e-9 * max(1.0, np.abs(qdd_ref).max())
        # Eq. (25): per-foot forces are affine in tau.
        legstiff.compute_contact_maps(m, d, st, pl, cd, q, v)
        assert np.allclose(cd.normal_map @ tau + cd.normal_offset, cd_forces(cd, st, lam_ref)[0], atol=1e-8 * scale)
        assert np.allclose(cd.tangent_map @ tau + cd.tangent_offset, cd_forces(cd, st, lam_ref)[1], atol=1e-8 * scale)


def cd_forces(cd, stance, lam):
    d = stance.dim
    N, f = [], []
    for i, foot in enumerate(stance.feet):
        li = lam[d * i:d * (i + 1)]
        N.append(foot.normal[:d] @ li)
        f.extend(foot.tangents[:d, t] @ li for t in range(d - 1))
    return np.array(N), np.array(f)


def cross2(a, b):
    return a[0] * b[1] - a[1] * b[0]


@pytest.mark.parametrize("depth", [0.0, 0.01])
def test_static_equilibrium_matches_hand_statics(depth):
    """Gravity-compensating torques (and the plane force when pressed) give zero accelerations; N and f
    match the statics of the whole robot and of the rear shank worked by hand."""
    sc = paper_scene(depth)
    m, st, pl, d, cd, q = sc.model, sc.stance, sc.plane, sc.data, sc.cd, sc.q0
    v = np.zeros(m.nv)
    legstiff.compute_constraint_terms(m, d, st, pl, cd, q, v)
    A, h_k = cd.A, cd.bias_with_plane
    C = np.linalg.svd(A)[2][A.shape[0]:].T  # null-space basis of A
    tau = np.linalg.lstsq(C.T @ sc.selector, C.T @ h_k, rcond=None)[0]
    qdd = legstiff.forward_dynamics(m, d, st, pl, cd, q, v, tau)
    assert np.abs(qdd).max() < 1e-10
    N_E, N_F = cd.normal_force
    f_E, f_F = cd.tangential_force
    assert np.array_equal(cd.N, cd.normal_force) and np.array_equal(cd.f, cd.tangential_force)  # the aliases

    pos = {f: m.frame_position(q, f)[:2] for f in ["E", "F", "D", "rear_shank"]}
    plane_force = pl.force(m.frame_position(q, "D")) * pl.normal[:2]
    assert np.linalg.norm(plane_force) == pytest.approx(1000.0 * depth, abs=1e-9)
    # Link centres of mass: every body is a uniform bar; its centre is the mean of its ends.
    coms, masses = [], []
    for body in m.bodies:
        R, p = m.frame_placement(q, body.name).R, m.frame_placement(q, body.name).p
        coms.append((R @ body.inertia.com + p)[:2])
        masses.append(body.inertia.mass)
    W = sum(masses) * G
    # Whole robot: vertical and horizontal force balance, moments about F.
    grav_moment_F = sum(cross2(c - pos["F"], [0.0, -mi * G]) for c, mi in zip(coms, masses))
    plane_moment_F = cross2(pos["D"] - pos["F"], plane_force)
    N_E_hand = -(grav_moment_F + plane_moment_F) / (pos["E"] - pos["F"])[0]
    N_F_hand = W - plane_force[1] - N_E_hand
    assert N_E == pytest.approx(N_E_hand, abs=1e-9)
    assert N_F == pytest.approx(N_F_hand, abs=1e-9)
    assert f_E + f_F == pytest.approx(-plane_force[0], abs=1e-9)
    # Rear shank about the rear knee: knee torque + foot reaction + shank weight.
    K = pos["rear_shank"]
    shank_com = 0.5 * (K + pos["F"])
    tau_knee = tau[1]
    # tau_knee + (F-K) x (f_F, N_F) + (c-K) x (0, -mg) = 0, solved for f_F.
    rF = pos["F"] - K
    f_F_hand = (tau_knee + rF[0] * N_F + cross2(shank_com - K, [0.0, -1.0 * G])) / rF[1]
    assert f_F == pytest.approx(f_F_hand, abs=1e-9)


def pd_hold(scene, tau0, kp=20.0, kd=0.5, wiggle=0.3):
    q0 = scene.q0

    def ctrl(t, q, v):
        qd = q0.copy()
        qd[-2] += wiggle * np.sin(5 * t)
        qd[-1] += wiggle * np.sin(7 * t)
        return tau0 + kp * (qd - q)[-len(tau0):] - kd * v[-len(tau0):]
    return ctrl


def static_torque(scene):
    m, q = scene.model, scene.q0
    legstiff.compute_constraint_terms(m, scene.data, scene.stance, scene.plane, scene.cd, q, np.zeros(m.nv))
    A = scene.cd.A
    C = np.linalg.svd(A)[2][A.shape[0]:].T
    return np.linalg.lstsq(C.T @ scene.selector, C.T @ scene.cd.bias_with_plane, rcond=None)[0]


def test_closure_residual_with_and_without_stabilisation():
    sc = paper_scene()
    tau0 = static_torque(sc)
    residual = {}
    for enabled in (True, False):
        s = legstiff.SimulationSettings(duration=2.0, time_step=5e-3, baumgarte=legstiff.Baumgarte(enabled=enabled))
        sim = legstiff.Simulator(sc.model, sc.stance, sc.plane, s)
        log = sim.run(sc.q0, np.zeros(9), pd_hold(sc, tau0))
        assert log.status == legstiff.SimulationStatus.COMPLETED
        assert log.samples == 401 and log.steps == 400
        residual[enabled] = log.closure_residual
    assert residual[True].max() < 1e-8
    # Unstabilised, the closure error accumulates: it ends far above the stabilised run and grows.
    drift = residual[False]
    assert drift[-1] > 20 * residual[True].max()
    assert drift[200:].max() > 2 * drift[:100].max()


def test_rk4_fourth_order():
    """Smooth case: constant torques, no plane (its force has a kink at first touch)."""
    sc = paper_scene()
    tau0 = static_torque(sc) + np.array([0.2, -0.1, 0.1, 0.2, -0.1, 0.1])

    def final(step):
        s = legstiff.SimulationSettings(duration=0.2, time_step=step, control_rate=50.0)
        log = legstiff.Simulator(sc.model, sc.stance, None, s).run(sc.q0, np.zeros(9), lambda t, q, v: tau0)
        return np.r_[log.q[-1], log.v[-1]]

    period = 1 / 50.0
    ref = final(period / 128)
    errors = [np.linalg.norm(final(period / k) - ref) for k in (2, 4, 8)]
    ratios = [errors[i] / errors[i + 1] for i in range(2)]
    assert all(12.0 < r < 20.0 for r in ratios), (errors, ratios)


def test_plane_force_continuous_at_first_touch():
    sc = paper_scene()
    pl = sc.plane
    n = pl.normal
    r0 = pl.point
    for s in [-1e-3, -1e-9, 0.0, 1e-9, 1e-3]:
        f = pl.force(r0 + s * n)
        assert pl.penetration(r0 + s * n) == pytest.approx(s, abs=1e-15)
        assert f == pytest.approx(1000.0 * max(-s, 0.0), abs=1e-12)
    # h_k equals h outside and departs from it continuously inside.
    m, d, cd = sc.model, sc.data, sc.cd
    gaps = []
    for depth in [-1e-3, 0.0, 1e-8, 1e-3]:
        scd = paper_scene(depth)
        legstiff.compute_constraint_terms(m, d, scd.stance, scd.plane, cd, scd.q0, np.zeros(9))
        gaps.append(np.linalg.norm(cd.bias_with_plane - m.nonlinear_effects(scd.q0, np.zeros(9))))
        assert cd.plane_force == pytest.approx(1000.0 * max(depth, 0.0), abs=1e-12)
    assert gaps[0] == 0.0 and gaps[1] == 0.0
    assert gaps[2] < 1e-4 and gaps[3] > 0.1


def test_b1_quaternion_correct_and_closed(b1_z1_path):
    sc = b1_scene(b1_z1_path)
    tau0 = static_torque(sc)
    s = legstiff.SimulationSettings(duration=0.5, time_step=1e-3)
    log = legstiff.Simulator(sc.model, sc.stance, sc.plane, s).run(sc.q0, np.zeros(sc.model.nv),
                                                                   pd_hold(sc, tau0, kp=10, kd=0.05, wiggle=0.2))
    assert log.status == legstiff.SimulationStatus.COMPLETED
    assert np.allclose(np.linalg.norm(log.q[:, 3:7], axis=1), 1.0, atol=1e-12)
    assert log.closure_residual.max() < 1e-8
    assert np.abs(log.q[-1] - log.q[0]).max() > 1e-3  # it moved


def test_contact_validity_flags():
    sc = paper_scene()
    tau0 = static_torque(sc)
    # Torques along -dN_E/dtau, sized by eq. (25) to pull the front foot E up with 5 N.
    legstiff.compute_contact_maps(sc.model, sc.data, sc.stance, sc.plane, sc.cd, sc.q0, np.zeros(9))
    row, N_E = sc.cd.normal_map[0], sc.cd.normal_map[0] @ tau0 + sc.cd.normal_offset[0]
    kick = tau0 - (N_E + 5.0) * row / (row @ row)
    log = legstiff.Simulator(sc.model, sc.stance, sc.plane, legstiff.SimulationSettings(duration=0.05)).run(
        sc.q0, np.zeros(9), lambda t, q, v: kick)
    assert (log.lift_off[:, 0] == (log.normal_force[:, 0] < 0)).all()
    assert log.lift_off.any()
    strict = legstiff.Stance(sc.model, [legstiff.Foot(f.frame_name, f.anchor, f.normal, 0.01) for f in sc.stance.feet])
    log = legstiff.Simulator(sc.model, strict, sc.plane, legstiff.SimulationSettings(duration=0.05)).run(
        sc.q0, np.zeros(9), lambda t, q, v: tau0)
    ratio = np.abs(log.tangential_force) / log.normal_force
    assert ((ratio > 0.01) == log.slip.astype(bool)).all() and log.slip.all()


class TestBadInput:
    def test_unknown_foot_frame(self):
        m = legstiff.models.paper_quadruped()
        with pytest.raises(ValueError, match="frame 'G' is not in model"):
            legstiff.Stance(m, [legstiff.Foot("G", [0.2, 0.0])])

    def test_normals(self):
        m = legstiff.models.paper_quadruped()
        with pytest.raises(ValueError, match="normal is zero"):
            legstiff.CompliantPlane(m, "D", [0, 0], [0, 0], 1000.0)
        with pytest.raises(ValueError, match="foot 0 .* normal is not finite"):
            legstiff.Stance(m, [legstiff.Foot("E", [0.2, 0.0], [np.nan, 1.0])])
        with pytest.raises(ValueError, match="z component"):
            legstiff.Stance(m, [legstiff.Foot("E", [0.2, 0.0], [0.0, 1.0, 1.0])])
        # Non-unit normals are normalised (documented).
        st = legstiff.Stance(m, [legstiff.Foot("E", [0.2, 0.0], [0.0, 5.0])])
        assert np.allclose(st.feet[0].normal, [0, 1, 0])

    def test_negative_stiffness(self):
        m = legstiff.models.paper_quadruped()
        with pytest.raises(ValueError, match="stiffness must be finite and non-negative"):
            legstiff.CompliantPlane(m, "D", [0, 0], [1, 0], -1.0)

    def test_simulation_settings(self):
        sc = paper_scene()
        with pytest.raises(ValueError, match="control_rate must be positive"):
            legstiff.Simulator(sc.model, sc.stance, sc.plane, legstiff.SimulationSettings(control_rate=0.0))
        with pytest.raises(ValueError, match="larger than the control period"):
            legstiff.Simulator(sc.model, sc.stance, sc.plane, legstiff.SimulationSettings(time_step=0.01))

    def test_no_feet(self):
        with pytest.raises(ValueError, match="stance has no feet"):
            legstiff.Stance(legstiff.models.paper_quadruped(), [])

    def test_divergence_stops_with_status_and_keeps_log(self):
        sc = paper_scene()
        settings = legstiff.SimulationSettings(duration=1.0)
        blow_up = lambda t, q, v: np.full(6, 1e300) if t > 0.1 else static_torque(sc)  # noqa: E731
        # The feet let go first: the point-foot model stops holding, and the run says so.
        log = legstiff.Simulator(sc.model, sc.stance, sc.plane, settings).run(sc.q0, np.zeros(9), blow_up)
        assert log.status == legstiff.SimulationStatus.CONTACT_LOST
        assert 20 <= log.samples < 201 and (log.slip[-1].any() or log.lift_off[-1].any())
        # With the stance enforced regardless, the state overflows.
        settings.stop_on_contact_loss = False
        sim = legstiff.Simulator(sc.model, sc.stance, sc.plane, settings)
        log = sim.run(sc.q0, np.zeros(9), blow_up)
        assert log.status == legstiff.SimulationStatus.DIVERGED
        assert 0 < log.samples < 201 and np.isfinite(log.q).all()
        log = sim.run(sc.q0, np.zeros(9), lambda t, q, v: np.full(6, np.nan))
        assert log.status == legstiff.SimulationStatus.CONTROLLER_NON_FINITE and log.samples == 0

    def test_controller_exception_propagates(self):
        sc = paper_scene()
        sim = legstiff.Simulator(sc.model, sc.stance, sc.plane, legstiff.SimulationSettings(duration=0.1))

        def broken(t, q, v):
            raise RuntimeError("boom")
        with pytest.raises(RuntimeError, match="boom"):
            sim.run(sc.q0, np.zeros(9), broken)
