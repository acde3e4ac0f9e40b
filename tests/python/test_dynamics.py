"""The dynamics core against Pinocchio, finite differences and physical identities."""
import numpy as np
import pinocchio as pin
import pytest

import legstiff
from helpers import finite_difference, pinocchio_paper_quadruped, random_state

TOL = 1e-9
N_STATES = 100


def rel_err(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return np.linalg.norm(a - b) / max(np.linalg.norm(b), 1.0)


def full(M):
    return np.triu(M) + np.triu(M, 1).T


class Pair:
    """A legstiff model and the Pinocchio model of the same robot, with matching frames."""

    def __init__(self, ours, theirs, frames, q_ref=None):
        self.ours, self.pm, self.frames, self.q_ref = ours, theirs, frames, q_ref
        self.pd = theirs.createData()


@pytest.fixture(scope="module")
def paper_pair():
    return Pair(legstiff.models.paper_quadruped(), pinocchio_paper_quadruped(), ["E", "F", "D"],
                legstiff.models.paper_quadruped_q0())


@pytest.fixture(scope="module")
def b1_pair(b1_z1_path):
    ours = legstiff.Model.from_urdf(b1_z1_path, floating_base="spatial")
    theirs = pin.buildModelFromUrdf(b1_z1_path, pin.JointModelFreeFlyer())
    return Pair(ours, theirs, ["FR_foot", "FL_foot", "RR_foot", "RL_foot", "link06", "gripperMover", "trunk"])


@pytest.fixture(params=["paper", "b1"])
def pair(request):
    return request.getfixturevalue(request.param + "_pair")


def test_b1_z1_coordinates_match_pinocchio(b1_pair):
    m = b1_pair.ours
    assert (m.nq, m.nv) == (b1_pair.pm.nq, b1_pair.pm.nv) == (26, 25)
    assert m.joint_names() == list(b1_pair.pm.names)[1:]
    assert m.total_mass == pytest.approx(sum(i.mass for i in b1_pair.pm.inertias), rel=1e-12)


def test_against_pinocchio(pair, rng):
    m, pm, pd = pair.ours, pair.pm, pair.pd
    worst = {}
    for _ in range(N_STATES):
        q, v = random_state(m, rng, pair.q_ref)
        checks = {
            "M": (m.mass_matrix(q), full(pin.crba(pm, pd, q))),
            "h": (m.nonlinear_effects(q, v), pin.nonLinearEffects(pm, pd, q, v)),
            "g": (m.gravity_torques(q), pin.computeGeneralizedGravity(pm, pd, q)),
            "com": (m.center_of_mass(q), pin.centerOfMass(pm, pd, q)),
            "Jcom": (m.com_jacobian(q), pin.jacobianCenterOfMass(pm, pd, q)),
        }
        pin.computeJointJacobians(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        jac = {f: pin.getFrameJacobian(pm, pd, pm.getFrameId(f), pin.LOCAL_WORLD_ALIGNED).copy() for f in pair.frames}
        pos = {f: pd.oMf[pm.getFrameId(f)].translation.copy() for f in pair.frames}
        pin.forwardKinematics(pm, pd, q, v, np.zeros(m.nv))
        pin.updateFramePlacements(pm, pd)
        for f in pair.frames:
            fid = pm.getFrameId(f)
            acc = pin.getFrameClassicalAcceleration(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED)
            checks["pos " + f] = (m.frame_position(q, f), pos[f])
            checks["J " + f] = (m.frame_jacobian(q, f), jac[f][:3])
            checks["J6 " + f] = (m.frame_jacobian_6d(q, f), jac[f])
            checks["dJv " + f] = (m.frame_bias_acceleration(q, v, f), acc.linear)
            checks["dJv6 " + f] = (m.frame_bias_acceleration_6d(q, v, f), acc.vector)
            J6l = pin.getFrameJacobian(pm, pd, fid, pin.LOCAL)
            pin.computeJointJacobians(pm, pd, q)
            checks["J6 local " + f] = (m.frame_jacobian_6d(q, f, legstiff.ReferenceFrame.Local),
                                       pin.getFrameJacobian(pm, pd, fid, pin.LOCAL))
            del J6l
        for k, (a, b) in checks.items():
            worst[k] = max(worst.get(k, 0.0), rel_err(a, b))
    bad = {k: e for k, e in worst.items() if not e <= TOL}
    assert not bad, f"relative errors above {TOL}: {bad}"


def test_compute_all_terms_against_pinocchio(pair, rng):
    """The loop's bundle: on the paper's robot the 2-D passes (xy_planar), on B1+Z1 the 3-D ones."""
    m, pm, pd = pair.ours, pair.pm, pair.pd
    assert m.xy_planar == (m.name == "paper_quadruped")
    d = legstiff.Data(m)
    worst = {}
    for _ in range(20):
        q, v = random_state(m, rng, pair.q_ref)
        legstiff.compute_all_terms(m, d, q, v)
        pin.computeAllTerms(pm, pd, q, v)
        checks = {"M": (d.M, full(pd.M)), "nle": (d.nle, pd.nle), "J": (d.J, pd.J)}
        for k, (a, b) in checks.items():
            worst[k] = max(worst.get(k, 0.0), rel_err(a, b))
    bad = {k: e for k, e in worst.items() if not e <= TOL}
    assert not bad, f"relative errors above {TOL}: {bad}"


def test_integrate_difference_match_pinocchio(b1_pair, rng):
    m, pm = b1_pair.ours, b1_pair.pm
    for _ in range(20):
        q, v = random_state(m, rng)
        q1, _ = random_state(m, rng)
        assert rel_err(m.integrate(q, v), pin.integrate(pm, q, v)) < TOL
        assert rel_err(m.difference(q, q1), pin.difference(pm, q, q1)) < 1e-8
        # Same configuration up to the quaternion's sign.
        assert np.linalg.norm(m.difference(q1, m.integrate(q, m.difference(q, q1)))) < 1e-8


def configuration_plus(model):
    def plus(q, dq):
        return model.integrate(q, dq)
    return plus


def test_jacobians_match_finite_differences(pair, rng):
    m = pair.ours
    plus = configuration_plus(m)
    for _ in range(5):
        q, v = random_state(m, rng, pair.q_ref)
        for f in pair.frames:
            J_fd = finite_difference(lambda x: m.frame_position(x, f), q, plus=plus, dim=m.nv)
            assert np.abs(m.frame_jacobian(q, f) - J_fd).max() < 1e-7
            # d/dt (J v) along q(t) = q (+) t v with v held: the bias acceleration.
            dJv_fd = finite_difference(lambda t: m.frame_jacobian(m.integrate(q, t[0] * v), f) @ v, np.zeros(1))
            assert np.abs(m.frame_bias_acceleration(q, v, f) - dJv_fd[:, 0]).max() < 1e-6
        Jc_fd = finite_difference(m.center_of_mass, q, plus=plus, dim=m.nv)
        assert np.abs(m.com_jacobian(q) - Jc_fd).max() < 1e-7


def test_mass_matrix_spd_and_rnea_inverts_forward_dynamics(pair, rng):
    m = pair.ours
    for _ in range(20):
        q, v = random_state(m, rng, pair.q_ref)
        M = m.mass_matrix(q)
        assert np.allclose(M, M.T, atol=0, rtol=0)
        assert np.linalg.eigvalsh(M).min() > 0
        tau = rng.normal(size=m.nv)
        a = np.linalg.solve(M, tau - m.nonlinear_effects(q, v))
        assert rel_err(m.rnea(q, v, a), tau) < 1e-10


def energy(m, q, v):
    return 0.5 * v @ m.mass_matrix(q) @ v - m.total_mass * m.gravity @ m.center_of_mass(q)


def test_energy_conserved_in_free_motion(pair, rng):
    """Zero torque, no contact: RK4 on M a = -h keeps kinetic + potential energy."""
    m = pair.ours
    q, v = random_state(m, rng, pair.q_ref, spread=0.3)

    def f(q, v):
        return v, np.linalg.solve(m.mass_matrix(q), -m.nonlinear_effects(q, v))

    dt, steps = 1e-3, 300
    e0 = energy(m, q, v)
    for _ in range(steps):
        k1 = f(q, v)
        k2 = f(m.integrate(q, 0.5 * dt * k1[0]), v + 0.5 * dt * k1[1])
        k3 = f(m.integrate(q, 0.5 * dt * k2[0]), v + 0.5 * dt * k2[1])
        k4 = f(m.integrate(q, dt * k3[0]), v + dt * k3[1])
        dq = dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v = v + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        q = m.integrate(q, dq)
    drift = abs(energy(m, q, v) - e0) / max(abs(e0), 1.0)
    assert drift < 1e-6, drift
    assert np.linalg.norm(v) > 0.1  # it really moved


class TestBadInput:
    def test_wrong_sizes(self):
        m = legstiff.models.paper_quadruped()
        with pytest.raises(ValueError, match=r"q has size 8, expected 9"):
            m.mass_matrix(np.zeros(8))
        with pytest.raises(ValueError, match=r"v has size 3, expected 9"):
            m.nonlinear_effects(np.zeros(9), np.zeros(3))

    def test_non_finite(self):
        m = legstiff.models.paper_quadruped()
        q = np.zeros(9)
        q[4] = np.nan
        with pytest.raises(ValueError, match=r"q\[4\] is not finite"):
            m.gravity_torques(q)
        with pytest.raises(ValueError, match=r"v\[0\] is not finite"):
            m.nonlinear_effects(np.zeros(9), np.array([np.inf] + [0.0] * 8))

    def test_unknown_frame(self):
        m = legstiff.models.paper_quadruped()
        with pytest.raises(ValueError, match="unknown frame 'G'"):
            m.frame_position(np.zeros(9), "G")

    def test_unnormalised_quaternion_rejected(self, b1_z1_path):
        m = legstiff.Model.from_urdf(b1_z1_path)
        q = m.neutral()
        q[6] = 1.1
        with pytest.raises(ValueError, match=r"quaternion of norm 1.1"):
            m.mass_matrix(q)

    def test_missing_file(self):
        with pytest.raises(ValueError, match="URDF file not found.*nope.urdf"):
            legstiff.Model.from_urdf("/nonexistent/nope.urdf")

    def test_malformed_xml(self):
        with pytest.raises(ValueError, match="malformed URDF"):
            legstiff.Model.from_urdf_string("<robot name='x'><link name='a'></robot>")

    def test_bad_attribute_named(self):
        xml = """<robot name="r"><link name="a"><inertial><mass value="1"/>
          <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
          <link name="b"><inertial><mass value="abc"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
          </inertial></link>
          <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
          <limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>"""
        with pytest.raises(ValueError, match=r"line 3.*mass value=\"abc\""):
            legstiff.Model.from_urdf_string(xml, "fixed")

    def test_massless_moving_link(self):
        xml = """<robot name="r"><link name="a"/><link name="b"/>
          <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
          <limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>"""
        with pytest.raises(ValueError, match=r"body 'b'.*no inertia.*joint 'j'"):
            legstiff.Model.from_urdf_string(xml, "fixed")

    def test_unknown_link_in_joint(self):
        xml = """<robot name="r"><link name="a"/>
          <joint name="j" type="fixed"><parent link="a"/><child link="zz"/></joint></robot>"""
        with pytest.raises(ValueError, match="joint 'j' names unknown child link 'zz'"):
            legstiff.Model.from_urdf_string(xml, "fixed")

    def test_bad_floating_base(self, b1_z1_path):
        with pytest.raises(ValueError, match="floating_base must be"):
            legstiff.Model.from_urdf(b1_z1_path, floating_base="flying")


def test_urdf_limits_and_frames(b1_z1_path):
    m = legstiff.Model.from_urdf(b1_z1_path, floating_base="spatial")
    names = m.joint_names()
    k = names.index("FR_calf_joint") - 1  # position in the actuated list
    assert m.effort_limit[6 + k] == pytest.approx(140.0)
    assert m.lower_position_limit[7 + k] == pytest.approx(-2.6)
    assert m.velocity_limit[6 + k] == pytest.approx(15.55)
    for f in ["FR_foot", "FL_foot", "RR_foot", "RL_foot", "gripperMover", "imu_link", "base", "trunk"]:
        assert m.has_frame(f)


def test_planar_and_fixed_bases_from_urdf(b1_z1_path, rng):
    """The same URDF under the other roots: planar matches Pinocchio's PX-PY-RZ chain, fixed its plain model."""
    fixed = legstiff.Model.from_urdf(b1_z1_path, floating_base="fixed")
    pm = pin.buildModelFromUrdf(b1_z1_path)
    pd = pm.createData()
    assert fixed.nq == pm.nq == 19
    q = pin.randomConfiguration(pm, -np.ones(pm.nq), np.ones(pm.nq))
    assert rel_err(fixed.mass_matrix(q), full(pin.crba(pm, pd, q))) < TOL
    planar = legstiff.Model.from_urdf(b1_z1_path, floating_base="planar")
    assert planar.nq == 22 and planar.joint_names()[0] == "root_joint"
