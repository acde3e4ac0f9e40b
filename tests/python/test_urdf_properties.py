"""The URDF reader over random robots hypothesis draws (derandomized): every well-formed tree of revolute,
continuous, prismatic and fixed joints loads with Pinocchio's coordinates (a continuous joint's (cos, sin) too),
integrate and difference, M(q), h(q, v) and link placements; every broken
one is rejected with a ValueError naming what is wrong. Pinocchio is the independent reader."""
import numpy as np
import pinocchio as pin
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import legstiff  # noqa: E402
from helpers import derandomized, examples  # noqa: E402

SETTINGS = settings(max_examples=examples(150), deadline=None, derandomize=derandomized(),
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
reached = {"revolute": 0, "continuous": 0, "prismatic": 0, "fixed": 0, "spatial": 0, "fixed_base": 0, "rotated_inertia": 0,
           "coordinate_axis": 0, "oblique_axis": 0}  # the last two: turning joints on each kinematics path

unit = st.floats(-1.0, 1.0, allow_nan=False)
angle = st.floats(-np.pi, np.pi, allow_nan=False)
vec3 = st.tuples(unit, unit, unit)


def fmt(x):
    return " ".join(repr(float(v)) for v in x)


@st.composite
def robots(draw):
    """A random tree: each link's parent is an earlier link, each joint a random type, placement, axis and limit.
    Inertias come from non-negative second moments (x, y, z): Ixx = y + z and so on always meet the triangle
    inequality, as a real body does."""
    n = draw(st.integers(1, 7))
    links, joints = [], []
    for i in range(n + 1):
        mass = draw(st.floats(0.05, 5.0))
        moments = np.array(draw(st.tuples(*[st.floats(1e-4, 0.2)] * 3)))
        I = np.diag([moments[1] + moments[2], moments[0] + moments[2], moments[0] + moments[1]])
        rpy = draw(st.tuples(angle, angle, angle)) if draw(st.booleans()) else (0.0, 0.0, 0.0)
        links.append((f"l{i}", mass, draw(vec3), rpy, I))
    for i in range(1, n + 1):
        kind = draw(st.sampled_from(["revolute", "continuous", "prismatic", "fixed"]))
        # Half about a signed coordinate axis, as most URDFs have (the kinematics' fast turn), half oblique.
        if draw(st.booleans()):
            axis = np.eye(3)[draw(st.integers(0, 2))] * draw(st.sampled_from([-1.0, 1.0]))
        else:
            axis = np.array(draw(vec3))
        if np.linalg.norm(axis) < 0.1:
            axis = np.array([0.0, 0.0, 1.0])
        axis /= np.linalg.norm(axis)
        lo = draw(st.floats(-3.0, 0.0))
        joints.append((f"j{i}", kind, f"l{draw(st.integers(0, i - 1))}", f"l{i}", draw(vec3),
                       draw(st.tuples(angle, angle, angle)), axis, lo, lo + draw(st.floats(0.1, 3.0)),
                       draw(st.floats(1.0, 100.0))))
    base = draw(st.sampled_from(["spatial", "fixed"]))
    return links, joints, base


def to_urdf(links, joints):
    out = ["<robot name='random'>"]
    for name, mass, xyz, rpy, I in links:
        out.append(f"<link name='{name}'><inertial><origin xyz='{fmt(xyz)}' rpy='{fmt(rpy)}'/>"
                   f"<mass value='{fmt([mass])}'/><inertia ixx='{fmt([I[0, 0]])}' iyy='{fmt([I[1, 1]])}' izz='{fmt([I[2, 2]])}' "
                   "ixy='0' ixz='0' iyz='0'/></inertial></link>")
    for name, kind, parent, child, xyz, rpy, axis, lo, hi, effort in joints:
        body = f"<parent link='{parent}'/><child link='{child}'/><origin xyz='{fmt(xyz)}' rpy='{fmt(rpy)}'/>"
        if kind != "fixed":
            body += (f"<axis xyz='{fmt(axis)}'/>"
                     f"<limit lower='{fmt([lo])}' upper='{fmt([hi])}' effort='{fmt([effort])}' velocity='10'/>")
        out.append(f"<joint name='{name}' type='{kind}'>{body}</joint>")
    out.append("</robot>")
    return "".join(out)


def pinocchio_model(xml, base):
    return pin.buildModelFromXML(xml, pin.JointModelFreeFlyer()) if base == "spatial" else pin.buildModelFromXML(xml)


@SETTINGS
@given(robot=robots(), seed=st.integers(0, 2**31 - 1))
def test_random_robots_load_as_pinocchio_reads_them(robot, seed):
    links, joints, base = robot
    xml = to_urdf(links, joints)
    ours, pm = legstiff.Model.from_urdf_string(xml, base), pinocchio_model(xml, base)
    pd = pm.createData()
    for kind in ("revolute", "continuous", "prismatic", "fixed"):
        reached[kind] += sum(j[1] == kind for j in joints)
    reached["spatial" if base == "spatial" else "fixed_base"] += 1
    reached["rotated_inertia"] += sum(any(r != 0.0 for r in link[3]) for link in links)
    for b in ours.bodies:
        if b.joint_type in (legstiff.JointType.Revolute, legstiff.JointType.Continuous):
            coordinate = np.count_nonzero(np.asarray(b.axis)) == 1  # a 1e-41 entry makes an axis oblique
            assert (b.axis_coordinate >= 0) == coordinate, (b.joint_name, b.axis, b.axis_coordinate)
            reached["coordinate_axis" if coordinate else "oblique_axis"] += 1
    assert (ours.nq, ours.nv) == (pm.nq, pm.nv)
    names = [n for n in pm.names[1:] if n != "root_joint"]
    assert [n for n in ours.joint_names() if n != "root_joint"] == names
    assert ours.total_mass == pytest.approx(sum(link[1] for link in links), rel=1e-12)
    rng = np.random.default_rng(seed)
    q = pin.randomConfiguration(pm, -np.ones(pm.nq), np.ones(pm.nq)) if base == "spatial" else \
        pin.normalize(pm, rng.uniform(-1.0, 1.0, pm.nq))  # a continuous joint's pair onto the unit circle
    if base == "spatial":
        q[:7] = np.r_[rng.uniform(-1, 1, 3), pin.Quaternion(pin.SE3.Random().rotation).coeffs()]
    v = rng.uniform(-1.0, 1.0, pm.nv)
    if pm.nv:  # a fixed base with only fixed joints has no coordinates
        M = pin.crba(pm, pd, q)
        M = np.triu(M) + np.triu(M, 1).T
        assert np.abs(ours.mass_matrix(q) - M).max() <= 1e-10 * max(1.0, np.abs(M).max())
        h = pin.nonLinearEffects(pm, pd, q, v)
        assert np.abs(ours.nonlinear_effects(q, v) - h).max() <= 1e-10 * max(1.0, np.abs(h).max())
    if pm.nv:  # the configuration ops as Pinocchio's (one layout: the joint names above are in the same order)
        q2 = ours.integrate(q, v)
        assert np.abs(q2 - pin.integrate(pm, q, v)).max() <= 1e-12
        assert np.abs(ours.difference(q, q2) - pin.difference(pm, q, q2)).max() <= 1e-10
    pin.framesForwardKinematics(pm, pd, q)
    for link in links:
        fid = pm.getFrameId(link[0])
        assert np.abs(ours.frame_position(q, link[0]) - pd.oMf[fid].translation).max() <= 1e-10


def test_the_random_robots_reached_every_joint_kind_and_base():
    # Runs after the property (file order): each kind must have been drawn, or the property said less than it names.
    assert all(count >= 10 for count in reached.values()), reached


BROKEN = {
    # mutation: (what it does to a valid document, what the error must name)
    "negative mass": (lambda x: x.replace("<mass value='1.0'", "<mass value='-1.0'", 1), "mass"),
    "non-finite origin": (lambda x: x.replace("xyz='0.1 0.0 0.0'", "xyz='nan 0.0 0.0'", 1), "xyz"),
    "unknown parent": (lambda x: x.replace("<parent link='l0'/>", "<parent link='nowhere'/>", 1), "nowhere"),
    "duplicate link": (lambda x: x.replace("<link name='l2'>", "<link name='l1'>", 1), "l1"),
    "two roots": (lambda x: x.replace("</robot>", "<link name='stray'><inertial><mass value='1'/>"
                                      "<inertia ixx='1' iyy='1' izz='1' ixy='0' ixz='0' iyz='0'/>"
                                      "</inertial></link></robot>"), "stray"),
    "inverted limits": (lambda x: x.replace("lower='-1.0' upper='1.0'", "lower='1.0' upper='-1.0'", 1), "j1"),
    "zero axis": (lambda x: x.replace("<axis xyz='0.0 0.0 1.0'/>", "<axis xyz='0 0 0'/>", 1), "axis"),
    "cycle": (lambda x: x.replace("<parent link='l1'/><child link='l2'/>", "<parent link='l2'/><child link='l1'/>",
                                  1), "l1"),
}


def valid_chain():
    links = [(f"l{i}", 1.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), np.eye(3) * 0.1) for i in range(3)]
    joints = [(f"j{i}", "revolute", f"l{i - 1}", f"l{i}", (0.1, 0.0, 0.0), (0.0, 0.0, 0.0),
               np.array([0.0, 0.0, 1.0]), -1.0, 1.0, 10.0) for i in (1, 2)]
    return to_urdf(links, joints)


@pytest.mark.parametrize("what", sorted(BROKEN))
def test_a_broken_robot_is_rejected_naming_the_fault(what):
    mutate, named = BROKEN[what]
    good = valid_chain()
    bad = mutate(good)
    assert bad != good, f"the mutation '{what}' did not apply"
    legstiff.Model.from_urdf_string(good, "fixed")
    with pytest.raises(ValueError, match=named):
        legstiff.Model.from_urdf_string(bad, "fixed")


def test_an_inertia_no_rigid_body_has_is_noted_and_the_dynamics_kept():
    good = valid_chain()
    head, tail = good.split("<link name='l1'>")
    odd = head + "<link name='l1'>" + tail.replace("izz='0.1'", "izz='5.0'", 1)  # l1's Izz above Ixx + Iyy
    assert odd != good
    assert legstiff.Model.from_urdf_string(good, "fixed").notes == []
    m, pm = legstiff.Model.from_urdf_string(odd, "fixed"), pin.buildModelFromXML(odd)
    assert any("body 'l1'" in n and "triangle inequality" in n for n in m.notes), m.notes
    q = np.array([0.3, -0.2])
    assert np.abs(m.mass_matrix(q) - pin.crba(pm, pm.createData(), q)).max() < 1e-12
