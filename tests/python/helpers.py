"""Shared test helpers: reference robots built in Pinocchio, random states, and finite differences."""
import os

import numpy as np

L = 0.2


def b1_z1_urdf():
    from importlib.metadata import distribution

    path = distribution("example-robot-data").locate_file(
        "cmeel.prefix/share/example-robot-data/robots/b1_description/urdf/b1-z1.urdf")
    path = str(path)
    assert os.path.exists(path), path
    return path


def pinocchio_paper_quadruped():
    """The paper's planar robot (docs/paper_example.md) built independently in Pinocchio, PX-PY-RZ base."""
    import pinocchio as pin

    m = pin.Model()
    m.gravity.linear = np.array([0.0, -9.81, 0.0])

    def bar(mass, length, centred):
        inertia = mass * length ** 2 / 12.0
        com = np.zeros(3) if centred else np.array([length / 2, 0.0, 0.0])
        return pin.Inertia(mass, com, np.diag([0.0, inertia, inertia]))

    def along_x(d):
        return pin.SE3(np.eye(3), np.array([d, 0.0, 0.0]))

    jx = m.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "base_x")
    jy = m.addJoint(jx, pin.JointModelPY(), pin.SE3.Identity(), "base_y")
    jb = m.addJoint(jy, pin.JointModelRZ(), pin.SE3.Identity(), "base_theta")
    m.appendBodyToJoint(jb, bar(2.0, 2 * L, True), pin.SE3.Identity())
    link = bar(1.0, L, False)
    tips = {}
    for prefix, parent, offset, tip in (("rear", jb, -L, "F"), ("front", jb, L, "E"), ("arm", jb, 0.0, "D")):
        j1 = m.addJoint(parent, pin.JointModelRZ(), along_x(offset), prefix + "_1")
        m.appendBodyToJoint(j1, link, pin.SE3.Identity())
        j2 = m.addJoint(j1, pin.JointModelRZ(), along_x(L), prefix + "_2")
        m.appendBodyToJoint(j2, link, pin.SE3.Identity())
        tips[tip] = (j2, along_x(L))
    for name, (joint, placement) in tips.items():
        m.addFrame(pin.Frame(name, joint, 0, placement, pin.FrameType.OP_FRAME))
    return m


def random_state(model, rng, q_ref=None, spread=1.0):
    """A random (q, v) for a legstiff model: unit quaternion, joints near q_ref."""
    q = np.array(model.neutral() if q_ref is None else q_ref, dtype=float)
    nq0 = {"Spatial": 7, "Planar": 3, "Fixed": 0}[model.floating_base.name]
    if nq0 == 7:
        q[:3] = rng.uniform(-1, 1, 3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
    elif nq0 == 3:
        q[:3] += rng.uniform(-0.5, 0.5, 3) * spread
    q = np.array(model.integrate_joints(q, rng.uniform(-1, 1, model.na) * spread))  # a (cos, sin) stays unit
    v = rng.uniform(-1, 1, model.nv) * 2.0
    return q, v


def finite_difference(f, x, eps=1e-6, plus=None, dim=None):
    """Central differences of f at x, one column per tangent direction: shape (len(f(x)), dim).

    plus(x, dx) moves x along the tangent vector dx (e.g. the configuration-space integrate); the default
    is x + dx with dim = len(x).
    """
    if plus is None:
        plus, dim = (lambda x_, dx: x_ + dx), len(x)
    cols = []
    for k in range(dim):
        dx = np.zeros(dim)
        dx[k] = eps
        cols.append((np.atleast_1d(f(plus(x, dx))) - np.atleast_1d(f(plus(x, -dx)))) / (2 * eps))
    return np.array(cols).T


def examples(default):
    """Hypothesis examples per property: `default` in the test run; LEGSTIFF_PROPERTY_EXAMPLES for a long run."""
    return int(os.environ.get("LEGSTIFF_PROPERTY_EXAMPLES", default))


def derandomized():
    """The test run draws the same examples every time; a long run draws new ones, from pytest's --hypothesis-seed,
    so that it can be split into chunks."""
    return "LEGSTIFF_PROPERTY_EXAMPLES" not in os.environ


def run_untuned(sc, engine, press_force):
    """A scenario on a robot the controller was never tuned on, in legstiff's simulator or in MuJoCo: every claim
    passes, and the plane force peaks within 5% of the press."""
    import pytest

    if engine == "mujoco":
        pytest.importorskip("mujoco")
        from legstiff import mujoco_run
        r = mujoco_run.run(sc)
    else:
        from legstiff import pipeline
        r = pipeline.run(sc)
    assert r.passed, [(c.name, c.value) for c in r.claims if not c.passed]
    assert r.metrics["controller"]["plane_force_max_N" if engine == "legstiff" else "plate_force_max_N"] <= \
        1.05 * press_force
    return r
