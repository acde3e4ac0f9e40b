"""MuJoCo as the independent engine: the scene matches legstiff's dynamics, the coordinate maps round-trip, and the
controller holds the force there, on compliant feet and against an environment it does not know."""
import copy
import json
import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")  # as legstiff.mujoco sets it, before MuJoCo picks its GL backend
mj = pytest.importorskip("mujoco")  # a test extra: installed by scripts/install.sh, so CI runs these

from legstiff import _core, cli, mujoco_run, pipeline, scenario  # noqa: E402
from legstiff import mujoco as lm  # noqa: E402
from helpers import b1_z1_urdf  # noqa: E402
from scenes import b1_scene  # noqa: E402

EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples")


def load(name):
    return scenario.paper() if name == "paper" else scenario.load(os.path.join(EXAMPLES, name))


@pytest.mark.parametrize("name", ["paper", "b1_z1_wall.toml", "anymal_ur5_wall.toml"])
def test_scene_mass_matrix_and_bias_forces_equal_legstiff(name):
    sc = load(name)
    stance, plane, _, _ = sc.build()
    scene = lm.Scene(sc.model, stance, plane)
    err = lm.check_dynamics(scene, samples=4, seed=3)
    assert err["mass_matrix"] <= 1e-9 and err["bias_forces"] <= 1e-9, err
    # Every velocity coordinate is mapped once, and the actuated ones to MuJoCo dofs, not the plate's.
    assert sorted(scene.dof_index) == sorted(set(scene.dof_index))
    assert scene.mj_model.jnt_dofadr[scene.plate_joint] not in set(scene.actuated_dofs)


@pytest.mark.parametrize("name", ["paper", "b1_z1_wall.toml"])
def test_state_round_trips_through_mujoco(name, rng):
    sc = load(name)
    stance, plane, _, _ = sc.build()
    scene = lm.Scene(sc.model, stance, plane)
    m = sc.model
    for _ in range(5):
        q = m.integrate(sc.q0, rng.uniform(-0.3, 0.3, m.nv))
        v = rng.uniform(-1, 1, m.nv)
        scene.set_state(q, v)
        q2, v2 = scene.state()
        assert np.abs(m.difference(q, q2)).max() < 1e-12
        assert np.abs(v - v2).max() < 1e-12
        # The feet sites sit on legstiff's foot frames (MuJoCo's kinematics, legstiff's FK).
        for i, f in enumerate(stance.feet):
            assert np.abs(scene.mj_data.site_xpos[scene.foot_sites[i]] - m.frame_position(q, f.frame_name)
                          ).max() < 1e-12


def mujoco_result(name, **engine):
    sc = load(name)
    sc.mujoco.update(engine)
    return mujoco_run.run(sc)


def test_b1_holds_the_force_on_mujoco_default_soft_feet():
    r = mujoco_result("b1_z1_wall.toml", foot_contact="default")
    c = r.metrics["controller"]
    assert abs(c["plate_force_error"]) <= 0.02
    assert max(c["max_foot_slip_m"].values()) < 5e-4
    assert max(c["out_of_contact_fraction"].values()) <= 1e-3
    assert max(c["p995_friction_ratio"].values()) <= r.scenario.friction_ratio
    assert r.passed, [(x.name, x.value) for x in r.claims if not x.passed]
    # The feet sink about 2 mm into the soft ground: without the end-effector correction the force is off.
    sc = copy.copy(r.scenario)
    sc.ee_position_gain = sc.ee_force_gain = 0.0
    sc.mujoco = dict(foot_contact="default")
    plain = mujoco_run.run(sc)
    assert abs(plain.metrics["controller"]["plate_force_error"]) > 0.02


@pytest.mark.parametrize("name", ["paper", "anymal_ur5_wall.toml"])
def test_every_claim_holds_in_mujoco_on_stiff_feet(name):
    # The two scenarios whose loaded feet left the ground before the contact impedance was chosen by the margin.
    r = mujoco_result(name)
    assert r.passed, [(x.name, x.value) for x in r.claims if not x.passed]
    c = r.metrics["controller"]
    assert max(c["out_of_contact_fraction"].values()) == 0.0 and min(c["min_lift_margin_N"].values()) > 0.0


def test_loaded_feet_lift_off_where_mujocos_contact_omits_jdot_v(monkeypatch):
    # With d = 0.99 at the surface the paper's loaded feet leave the ground for single steps. Every such step
    # follows, within 20 ms, a step where N < D a_n: the contact's rest point was above the ground.
    monkeypatch.setitem(lm.FOOT_CONTACTS, "stiff", ("0.002 1", "0.99 0.999 0.001"))
    log = mujoco_result("paper").logs["controller"]
    out = log.normal_force <= 0.0
    assert out.sum() > 20  # the case is reached
    negative = log.lift_margin < 0.0
    assert all(negative[max(0, k - 40):k, i].any() for k, i in zip(*np.nonzero(out)))
    # In contact and far from any lift-off, the margin is positive: it is no sign that is always negative.
    assert np.nanmax(log.lift_margin) > 10.0


def test_campaign_variants_that_pass_in_legstiff_pass_in_mujoco():
    from legstiff import campaign

    own = campaign.run("paper", 10, seed=0, workers=1)
    mj_rows = {r["index"]: r for r in campaign.run("paper", 10, seed=0, workers=1, engine="mujoco")}
    passed = [r["index"] for r in own if r["class"] == "passed"]
    assert len(passed) >= 5  # enough variants reach the closed loop for the comparison to mean something
    assert [(i, mj_rows[i]["reason"]) for i in passed if mj_rows[i]["class"] != "passed"] == []


@pytest.mark.parametrize("engine", [{"stiffness_scale": 2.0}, {"stiffness_scale": 0.5}, {"normal_tilt_deg": 10.0}])
def test_force_goal_holds_in_an_unknown_environment(engine):
    sc = load("b1_z1_wall.toml")
    sc.estimate_environment = True
    sc.mujoco.update(engine, extra_duration=2.0)
    r = mujoco_run.run(sc)
    c = r.metrics["controller"]
    assert abs(c["plate_force_error"]) <= 0.03, c["plate_force_final_N"]
    # The online estimate against MuJoCo's true plate (an independent reference).
    ctrl = r.logs["controller"]
    assert abs(ctrl.plane_stiffness[-1] / r.true_plane.stiffness - 1.0) < 0.05


def test_paper_baseline_leaves_the_friction_band_in_mujoco():
    sc = load("paper")
    stance, plane, _, _ = sc.build()
    prep = pipeline.prepare(sc)
    scene = lm.Scene(sc.model, stance, plane)
    ctrl = _core.Controller(sc.model, stance, plane,
                            pipeline.controller_settings(prep.scenario, _core.ControllerMode.Baseline, 1000.0))
    log = lm.simulate(scene, ctrl, prep.trajectory, 1.0, 1000.0, sc.q0)
    assert log.friction_ratio.max() > sc.friction_ratio


def test_cli_engine_mujoco_writes_its_section(tmp_path):
    rc = cli.main(["run", os.path.join(EXAMPLES, "b1_z1_wall.toml"), "--engine", "mujoco", "--out", str(tmp_path),
                   "--quiet"])
    with open(tmp_path / "summary.json") as fh:
        s = json.load(fh)
    assert rc == 0 and s["engine"] == "mujoco" and s["passed"]
    assert s["mujoco"]["dynamics_check"]["mass_matrix"] <= 1e-9
    for f in ["mujoco_plate_force.png", "mujoco_friction_ratio.png", "mujoco_slip.png", "report.md"]:
        assert (tmp_path / f).exists()


def test_bad_engine_settings_name_the_field(tmp_path):
    sc = load("b1_z1_wall.toml")
    sc.mujoco["rate"] = 333.0  # 1/333 s is no whole number of 0.5 ms steps
    with pytest.raises(scenario.ScenarioError, match="mujoco.rate"):
        mujoco_run.EngineSettings.from_scenario(sc)
    sc.mujoco = {"foot_contact": "soft"}
    with pytest.raises(scenario.ScenarioError, match="mujoco.foot_contact"):
        mujoco_run.EngineSettings.from_scenario(sc)


def test_video_renders_frames_or_says_why_not(tmp_path):
    import io

    from legstiff import video

    r = mujoco_result("paper")
    msg = io.StringIO()
    path = video.write(r, str(tmp_path), msg)
    try:
        mj.Renderer(mj.MjModel.from_xml_string("<mujoco/>"), 8, 8).close()
        gl = True
    except Exception:  # noqa: BLE001
        gl = False
    if gl:  # scripts/install.sh installs Mesa's EGL, so CI takes this branch
        from PIL import Image

        assert path and os.path.exists(path)
        img = Image.open(path)
        assert img.n_frames > 10 and img.size == (video.SIZE[1], video.SIZE[0])
    else:
        assert path == "" and "no OpenGL" in msg.getvalue()


def test_a_run_that_diverges_before_the_reference_starts_is_measured_not_raised():
    # ANYmal+UR5's baseline (24) blows up in MuJoCo while holding q0 (the settle, t < 0): MuJoCo would reset its
    # state and go on. The run stops there, the baseline's figures are NaN, and the QP run is unaffected.
    r = mujoco_result("anymal_ur5_wall.toml")
    base, ctrl = r.metrics["baseline"], r.metrics["controller"]
    assert base["diverged_at_s"] is not None and base["diverged_at_s"] < 0.0 and base["steps"] == 0
    assert ctrl["diverged_at_s"] is None and abs(ctrl["plate_force_error"]) <= 0.02
    stable = next(c for c in r.claims if c.name.startswith("MuJoCo's simulation stays stable"))
    assert stable.passed


def test_urdf_meshes_are_resolved_drawn_and_massless(tmp_path):
    from legstiff import urdf_visuals as uv

    # package:// resolution and the ROS visual/collision layout, on a tree of our own.
    pkg = tmp_path / "share" / "my_robot"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes" / "visual").mkdir(parents=True)
    (pkg / "meshes" / "collision").mkdir(parents=True)
    (pkg / "meshes" / "visual" / "arm.dae").write_text("")
    (pkg / "meshes" / "collision" / "arm.STL").write_text("")
    urdf = str(pkg / "urdf" / "r.urdf")
    found = uv.resolve_mesh("package://my_robot/meshes/visual/arm.dae", urdf)
    assert found == str(pkg / "meshes" / "visual" / "arm.dae")
    assert uv.readable(found) == str(pkg / "meshes" / "collision" / "arm.STL")
    assert uv.resolve_mesh("package://my_robot/meshes/visual/none.dae", urdf) is None
    assert uv.resolve_mesh("../meshes/visual/arm.dae", urdf) == os.path.join(str(pkg / "urdf"), "../meshes/visual/arm.dae")
    # B1+Z1: the Z1's meshes are drawn, B1's COLLADA-only ones are named as left out; M and h do not change.
    sc = load("b1_z1_wall.toml")
    meshes, left_out = uv.urdf_visuals(sc.model, sc.urdf_files)
    assert len(meshes) >= 9 and all(os.path.exists(m.file) and m.file.lower().endswith(".stl") for m in meshes)
    assert any("trunk.dae" in x for x in left_out)
    stance, plane, _, _ = sc.build()
    scene = lm.Scene(sc.model, stance, plane, lm.SceneOptions(visual_meshes=tuple(meshes)))
    assert scene.mj_model.nmesh == len(meshes)
    err = lm.check_dynamics(scene, samples=2, seed=1)
    assert err["mass_matrix"] <= 1e-9 and err["bias_forces"] <= 1e-9


def test_a_body_no_rigid_body_can_be_is_named_or_balanced_on_request():
    # Principal moments (0.01, 0.01, 0.05): A + B < C. legstiff notes it; MuJoCo's compiler would reject the scene
    # with its own error, which names no link of the URDF.
    urdf = """<robot name="bad_inertia">
      <link name="base"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/>
      </inertial></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
        <origin xyz="0 0 0.3"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
      <link name="arm"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
        <inertia ixx="0.01" iyy="0.01" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="toe_joint" type="fixed"><parent link="arm"/><child link="toe"/><origin xyz="0.2 0 0"/></joint>
      <link name="toe"/>
    </robot>"""
    model = _core.Model.from_urdf_string(urdf, "fixed")
    assert any("arm" in n and "triangle" in n for n in model.notes), model.notes
    stance = _core.Stance.at_configuration(model, np.zeros(model.nq), ["toe"])
    with pytest.raises(ValueError, match=r"body 'arm'.*triangle inequality.*balance_inertia=True"):
        lm.Scene(model, stance, None)
    scene = lm.Scene(model, stance, None, lm.SceneOptions(balance_inertia=True))
    # MuJoCo replaced the three moments by their mean: the arm differs from the Model's, as the option says.
    k = scene.mj_model.body("arm").id
    assert np.allclose(scene.mj_model.body_inertia[k], 0.07 / 3, rtol=1e-12)


def _unreachable_press(robot):
    """A reference past what the feet's friction holds: (model, stance, plane, q0, reference, settings, drift limit).
    The paper's arm 0.3 rad into the wall; B1+Z1's gripper 0.1 m into it (the Z1's joints by the pseudo-inverse of
    its Jacobian) at zeta = 0.1, where about 60 N of push would already slide the feet."""
    if robot == "paper":
        sc = load("paper")
        stance, plane, _, _ = sc.build()
        m, q0 = sc.model, sc.q0
        qb = q0.copy()
        qb[8] += 0.02
        qb[-2:] -= 0.3
        return m, stance, plane, q0, _core.PolynomialTrajectory(m, q0, qb, 0.6), _core.ControllerSettings(), 0.02
    sc = b1_scene(b1_z1_urdf())
    m, q0 = sc.model, sc.q0
    J = np.asarray(m.frame_jacobian(q0, "gripperMover"))[:, m.nv - 6:]
    normal = np.asarray(sc.plane.normal)
    qb = q0.copy()
    qb[m.nq - 6:] += np.linalg.pinv(J) @ (-0.1 * normal)
    s = _core.ControllerSettings()
    s.friction_ratio, s.min_normal_force = 0.1, 20.0
    return m, sc.stance, sc.plane, q0, _core.PolynomialTrajectory(m, q0, qb, 1.0), s, 0.15


@pytest.mark.parametrize("robot", ["paper", "b1_z1"])
def test_an_unreachable_press_keeps_the_stance_in_mujoco(robot):
    """A robot asked to press past what its feet's friction can hold, run on MuJoCo's measured state: the relaxed
    QP gives way on the arm, and the stance holds in the independent engine too. No foot slips more than 0.1 mm or
    lifts, every friction ratio stays within zeta, and the run never diverges or fails. B1+Z1's body sways back
    and forth (up to about 11 cm) as the arm leaves and finds the wall again; the paper's stays within 2 cm. With
    the torque-sized residual priced instead, both lost their feet (the paper's slid 2.6 m, B1+Z1 diverged)."""
    m, stance, plane, q0, ref, settings, drift = _unreachable_press(robot)
    zeta = settings.friction_ratio
    log = lm.simulate(lm.Scene(m, stance, plane), _core.Controller(m, stance, plane, settings), ref, 3.0, 1000.0, q0)
    relaxed = log.status.count("RELAXED")
    print(robot, "RELAXED", relaxed, "of", len(log.status), "plate max", log.plate_force.max(), "slip max",
          log.slip.max(), "drift", np.abs(log.q[:, :2] - q0[:2]).max())
    assert log.diverged_at is None and len(log.status) == 3000
    assert relaxed > 1000 and log.status.count("OPTIMAL") + relaxed == 3000  # reached, and never FAILED
    assert log.slip.max() < 1e-4 and log.height.max() < 1e-4
    assert log.friction_ratio.max() <= zeta + 1e-3
    assert np.abs(log.q[:, :2] - q0[:2]).max() < drift
