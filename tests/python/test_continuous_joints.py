"""A robot with continuous joints, (cos, sin) each as in Pinocchio, through everything a user runs: the scenario,
the planner, the reference, the controller and the simulator. Its twin is B1+Z1 as shipped, whose arm joints are
revolute with limits that do not bind in this task (asserted): the same robot, so the figures agree."""
import os
import re

import numpy as np
import pytest

from legstiff import _core, pipeline, scenario
from helpers import run_untuned

EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples")
ARM = ["joint1", "joint2", "joint3", "joint5", "joint6"]  # joint4 meets its URDF limit in this task: kept revolute


def as_continuous(rev_model, q):
    """The continuous twin's q at the revolute model's q: each arm angle as (cos, sin)."""
    out = []
    for b in rev_model.bodies:
        a = q[b.idx_q:b.idx_q + b.nq]
        out += [np.cos(a[0]), np.sin(a[0])] if b.joint_name in ARM else list(a)
    return np.array(out)


def continuous_scenarios(tmp_path):
    """(revolute, continuous): the B1+Z1 wall scenario, and the same with five of the arm's joints continuous."""
    doc = scenario.read_toml(os.path.join(EXAMPLES, "b1_z1_wall.toml"))
    # A continuous joint's (cos, sin) takes no box bound on its travel; the twin goes without one too.
    doc.setdefault("planner", {})["joint_travel"] = "none"
    rev = scenario.from_dict(doc, EXAMPLES, "b1-z1", "b1_z1")
    text = open(rev.urdf_files[0][0]).read()
    for j in ARM:
        text, n = re.subn(rf'(<joint\s+name="{j}"\s+type=")revolute(")', r"\1continuous\2", text)
        assert n == 1, j
    urdf = tmp_path / "b1-z1-continuous.urdf"
    urdf.write_text(text)
    doc["robot"].pop("urdf_package")
    doc["robot"]["urdf"] = str(urdf)
    doc["robot"]["q0"] = [float(x) for x in as_continuous(rev.model, rev.q0)]
    return rev, scenario.from_dict(doc, EXAMPLES, "b1-z1-continuous", "b1_z1_continuous")


def test_a_robot_with_continuous_joints_runs_as_its_revolute_twin(tmp_path):
    rev, con = continuous_scenarios(tmp_path)
    arm = [b for b in con.model.bodies if b.joint_name in ARM]
    assert len(arm) == 5 and all(b.joint_type == _core.JointType.Continuous and b.nq == 2 for b in arm)
    assert (con.model.nq, con.model.nv) == (rev.model.nq + 5, rev.model.nv)
    # End to end: every claim holds, and the planned pairs are unit.
    b = pipeline.run(con)
    assert b.passed, [(c.name, c.value) for c in b.claims if not c.passed]
    for x in arm:
        assert abs(np.hypot(*b.plan.q[x.idx_q:x.idx_q + 2]) - 1.0) < 1e-9
    assert any(name == "continuous_joint_norm" for name in b.plan.residuals)

    # The twins on one plan (the revolute's, whose arm limits do not bind): the reference, the controller and the
    # simulated run agree sample by sample.
    q_f = pipeline.plan(rev)[0]["result"].q
    idx = [x.idx_q for x in rev.model.bodies if x.joint_name in ARM]
    lo, hi = np.array(rev.model.lower_position_limit)[idx], np.array(rev.model.upper_position_limit)[idx]
    assert np.all(q_f[idx] > lo + 1e-3) and np.all(q_f[idx] < hi - 1e-3), (q_f[idx], lo, hi)
    logs = []
    for sc, q in ((rev, q_f), (con, as_continuous(rev.model, q_f))):
        stance, plane, _, target = sc.build()
        sc_run, traj, _ = pipeline.reference(sc, q, stance, plane, target)
        ctrl = pipeline.controller(sc_run, stance, plane)
        ctrl.set_reference(traj)
        sim = _core.Simulator(sc.model, stance, plane, _core.SimulationSettings(
            duration=sc_run.sim_duration, time_step=sc_run.sim_step, control_rate=sc_run.rate))
        logs.append(sim.run(sc.q0, np.zeros(sc.model.nv), ctrl))
    la, lb = logs
    assert len(la.t) == len(lb.t) > 100 and lb.status == la.status == _core.SimulationStatus.COMPLETED
    assert list(la.controller_statuses) == list(lb.controller_statuses)
    tau_a, tau_b = np.asarray(la.tau), np.asarray(lb.tau)
    assert np.abs(tau_b - tau_a).max() < 1e-6 * np.abs(tau_a).max()
    assert np.abs(np.asarray(lb.plane_force) - np.asarray(la.plane_force)).max() < 1e-7
    qa = np.array([as_continuous(rev.model, q) for q in np.asarray(la.q)])
    assert np.abs(np.asarray(lb.q) - qa).max() < 1e-9


def test_mujoco_sees_a_continuous_joint_as_an_unlimited_hinge(tmp_path, rng):
    mj = pytest.importorskip("mujoco")
    from legstiff import mujoco as lm
    _, con = continuous_scenarios(tmp_path)
    m = con.model
    stance, plane, _, _ = con.build()
    scene = lm.Scene(m, stance, plane)
    for x in m.bodies:
        if x.joint_name in ARM:
            j = scene.mj_model.joint(x.joint_name)
            assert j.type[0] == mj.mjtJoint.mjJNT_HINGE and not scene.mj_model.jnt_limited[j.id]
    err = lm.check_dynamics(scene, samples=3, seed=2)
    assert err["mass_matrix"] <= 1e-9 and err["bias_forces"] <= 1e-9, err
    turned = 0
    for _ in range(5):
        step = rng.uniform(-3.0, 3.0, m.nv)  # arm angles past +-pi/2 and beyond the URDF's revolute limits
        q = m.integrate(con.q0, step)
        v = rng.uniform(-1, 1, m.nv)
        scene.set_state(q, v)
        q2, v2 = scene.state()
        assert np.abs(q2 - q).max() < 1e-12 and np.abs(v2 - v).max() < 1e-12
        turned += sum(abs(np.arctan2(q[x.idx_q + 1], q[x.idx_q])) > np.pi / 2 for x in m.bodies if x.joint_name in ARM)
        for i, f in enumerate(stance.feet):
            assert np.abs(scene.mj_data.site_xpos[scene.foot_sites[i]] - m.frame_position(q, f.frame_name)).max() < 1e-12
    assert turned > 0


@pytest.mark.parametrize("engine", ["legstiff", "mujoco"])
def test_anymal_with_a_kinova_arm_untuned_passes_every_claim(engine):
    """ANYmal B with a Kinova Jaco, three continuous joints, on the settings of anymal_ur5_wall.toml: a robot the
    controller was never tuned on, in legstiff's simulator and in MuJoCo."""
    sc = scenario.load(os.path.join(EXAMPLES, "anymal_kinova_wall.toml"))
    continuous = [b.joint_name for b in sc.model.bodies if b.joint_type == _core.JointType.Continuous]
    assert len(continuous) == 3 and sc.model.nq == sc.model.nv + 4
    run_untuned(sc, engine, 15.0)
