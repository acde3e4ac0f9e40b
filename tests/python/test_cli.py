"""End to end: `legstiff reproduce` and `legstiff run` on the shipped scenarios, and rejected scenario files."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import legstiff
from legstiff import _core, cli, scenario
from helpers import run_untuned

EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples")
GOLDEN_METRICS = {"final_position_error_m", "plane_force_final_N", "min_normal_force_N", "max_abs_friction_ratio",
                  "max_abs_torque_Nm", "status_counts", "max_closure_residual_m", "contact_violation_samples"}
FIGURES = ["fig5_planner_cost.png", "fig6_ee_x.png", "fig7_ee_y.png", "fig8_ee_path.png", "fig9_torques.png",
           "fig10_normal_forces.png", "fig11_friction_ratio.png", "fig12_baseline_friction_ratio.png",
           "fig13_plane_force.png"]


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("reproduce"))
    rc = cli.main(["reproduce", "--out", out, "--quiet"])
    with open(os.path.join(out, "summary.json")) as fh:
        return rc, out, json.load(fh)


def test_reproduce_passes_every_claim(reproduced):
    rc, out, s = reproduced
    assert rc == 0, [c for c in s["claims"] if not c["passed"]]
    c = s["controller"]
    assert c["final_position_error_m"] < 1e-3
    assert abs(c["plane_force_final_N"] - 10.0) < 0.2
    assert min(c["min_normal_force_N"].values()) >= 10.0 - 1e-6
    assert max(c["max_abs_friction_ratio"].values()) <= 0.2 + 1e-6
    assert c["max_abs_torque_Nm"] <= 10.0
    assert c["status_counts"] == {"OPTIMAL": 401}
    assert c["max_closure_residual_m"] < 1e-8
    assert c["contact_violation_samples"] == 0
    # The paper: without the no-slip constraints the friction ratio leaves +-0.2.
    assert max(s["baseline"]["max_abs_friction_ratio"].values()) > 0.2
    assert s["planner"]["status"] == "SOLVED" and s["planner"]["max_constraint_violation"] < 1e-8
    assert 0.38 < s["planner"]["q_f"][1] < 0.41
    assert s["path_check"]["feasible"] and s["path_check"]["samples"] == 121


def test_summary_keys_golden(reproduced):
    _, _, s = reproduced
    assert {"controller", "baseline", "planner", "timing", "reference", "task_space"} <= set(s)
    assert {"max_foot_drift_m", "duration_s", "kind"} <= set(s["reference"])
    assert "plane_force_max_N" in s["controller"]
    for side in ("controller", "baseline"):
        assert GOLDEN_METRICS <= set(s[side])
        assert set(s[side]["min_normal_force_N"]) == {"E", "F"}
        assert set(s[side]["max_abs_friction_ratio"]) == {"E", "F"}
    assert {"status", "cost", "max_constraint_violation", "q_f", "tau_f"} <= set(s["planner"])
    assert len(s["planner"]["q_f"]) == 9 and len(s["planner"]["tau_f"]) == 6
    assert {"controller_update_us_median", "controller_update_us_p99", "simulation_wall_s"} <= set(s["timing"])


def test_figures_and_report_written(reproduced):
    _, out, _ = reproduced
    for f in FIGURES:
        path = os.path.join(out, f)
        assert os.path.getsize(path) > 5000, f
        with open(path, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    report = open(os.path.join(out, "report.md")).read()
    assert "feet never below N_L" in report and "| pass |" in report and "FAIL" not in report


@pytest.mark.parametrize("name", ["paper.toml", "b1_z1_wall.toml"])
def test_example_scenarios_pass_their_claims(name, tmp_path):
    rc = cli.main(["run", os.path.join(EXAMPLES, name), "--out", str(tmp_path), "--quiet"])
    s = json.load(open(tmp_path / "summary.json"))
    assert rc == 0, [c for c in s["claims"] if not c["passed"]]
    press = s["target"]["press_force_N"]
    assert abs(s["controller"]["plane_force_final_N"] - press) <= 0.02 * press
    assert s["controller"]["final_position_error_m"] <= 1e-3


def test_paper_toml_is_the_reproduce_scenario():
    a, b = scenario.paper(), scenario.load(os.path.join(EXAMPLES, "paper.toml"))
    assert (a.q0 == b.q0).all() and a.press_force == b.press_force and (a.slide == b.slide).all()


def write(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text(text)
    return str(p)


BASE = open(os.path.join(EXAMPLES, "paper.toml")).read()


@pytest.mark.parametrize("edit,message", [
    (("[plane]", "[plane]\ncolour = 1"), r"unknown key plane\.colour"),
    (("stiffness = 1000.0", "stiffness = \"stiff\""), r"plane\.stiffness must be a number >= 0"),
    (('feet = ["E", "F"]', 'feet = ["E", "G"]'), r"frame 'G' .* is not in the model"),
    (("q0 = [0.0, ", "q0 = ["), r"robot\.q0 has 8 entries, expected nq = 9"),
    (("[limits]", "[limitz]"), r"unknown section \[limitz\]"),
    (("rate = 200.0", "rate = -5.0"), r"control\.rate must be a number > 0"),
    (("slide = [-0.025, 0.04330127018922193]", "slide = [0.05, 0.0]"), r"task\.slide must lie in the plane"),
])
def test_bad_scenarios_rejected_naming_the_field(tmp_path, edit, message, capsys):
    path = write(tmp_path, BASE.replace(*edit, 1))
    with pytest.raises(scenario.ScenarioError, match=message):
        scenario.load(path)
    assert cli.main(["run", path, "--quiet"]) == 2
    assert "legstiff: error:" in capsys.readouterr().err


def test_urdf_path_relative_to_the_file(tmp_path, b1_z1_path):
    text = open(os.path.join(EXAMPLES, "b1_z1_wall.toml")).read()
    text = text.replace('urdf_package = "example-robot-data"\n', "")
    text = text.replace('urdf = "robots/b1_description/urdf/b1-z1.urdf"', 'urdf = "robot/b1-z1.urdf"')
    (tmp_path / "robot").mkdir()
    (tmp_path / "robot" / "b1-z1.urdf").write_text(open(b1_z1_path).read())
    sc = scenario.load(write(tmp_path, text))
    assert sc.model.nq == 26
    with pytest.raises(scenario.ScenarioError, match="robot.urdf 'robot/missing.urdf' not found"):
        scenario.load(write(tmp_path, text.replace("robot/b1-z1.urdf", "robot/missing.urdf")))


def test_help_and_version():
    run = lambda *a: subprocess.run([sys.executable, "-m", "legstiff.cli", *a], capture_output=True, text=True)  # noqa
    h = run("--help")
    assert h.returncode == 0 and "reproduce" in h.stdout and "run FILE" in h.stdout and "exit" in h.stdout
    assert "--out" in run("run", "--help").stdout
    v = run("--version")
    assert v.returncode == 0 and v.stdout.startswith("legstiff ")


def test_progress_bar_only_after_its_delay():
    import io
    import time

    quick = io.StringIO()
    p = cli.Progress(quick, delay=10.0)
    p("simulation", 0.5)
    p("simulation", 1.0)
    p.close()
    assert quick.getvalue() == ""
    slow = io.StringIO()
    p = cli.Progress(slow, delay=0.01)
    p("planner", 0.0)
    time.sleep(0.03)
    p("planner", None)
    p("planner", 1.0)
    p.close()
    out = slow.getvalue()
    assert "planner" in out and "100.0%" in out and "..." in out and out.endswith("\n")


def test_run_assembled_robot(tmp_path):
    """ANYmal C with a UR5, assembled from two URDFs by [robot.arm]: 24 velocities, every claim passes."""
    out = str(tmp_path / "anymal")
    rc = cli.main(["run", os.path.join(EXAMPLES, "anymal_ur5_wall.toml"), "--out", out, "--quiet"])
    with open(os.path.join(out, "summary.json")) as fh:
        s = json.load(fh)
    assert rc == 0, [c for c in s["claims"] if not c["passed"]]
    assert len(s["planner"]["q_f"]) == 25 and s["reference"]["max_foot_drift_m"] <= 1e-9
    assert s["controller"]["plane_force_max_N"] <= 1.05 * 25.0


@pytest.mark.parametrize("engine", ["legstiff", "mujoco"])
def test_hyq_with_a_panda_untuned_passes_every_claim(engine):
    """HyQ with a Franka Panda on its trunk, on anymal_ur5_wall.toml's settings untouched: a robot and an arm the
    controller was never tuned on, in legstiff's simulator and in MuJoCo."""
    sc = scenario.load(os.path.join(EXAMPLES, "hyq_panda_wall.toml"))
    assert sc.model.nv == 27 and sc.press_force == 25.0
    run_untuned(sc, engine, 25.0)


HYQ_LEGS_FIRST = [0.0, 0.0, 0.5775, 0.0, 0.0, 0.0, 1.0] + [-0.2, 0.75, -1.5, -0.2, -0.75, 1.5] * 2 + \
    [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.001, 0.001]


def hyq_with_list_q0(q0):
    """hyq_panda_wall.toml with its [robot.q0] table replaced by the list q0."""
    text = open(os.path.join(EXAMPLES, "hyq_panda_wall.toml")).read()
    start, end = text.index("[robot.q0]\n"), text.index("\n[robot.arm]\n")
    return text[:start].replace('end_effector = "panda_hand_tcp"\n',
                                f'end_effector = "panda_hand_tcp"\nq0 = {[float(x) for x in q0]!r}\n') + text[end + 1:]


def test_q0_by_joint_name_is_q_in_the_model_order(tmp_path):
    """The table gives the q that the list in the model's order gives, whose arm entries sit between the legs'."""
    sc = scenario.load(os.path.join(EXAMPLES, "hyq_panda_wall.toml"))
    m = sc.model
    order = [b.joint_name for b in m.bodies if b.nq]
    assert order.index("panda_joint1") < order.index("rf_haa_joint")  # the case the table spares the user
    knee = next(b for b in m.bodies if b.joint_name == "rf_kfe_joint")
    assert sc.q0[knee.idx_q] == -1.5 and (sc.q0[:7] == [0.0, 0.0, 0.5775, 0.0, 0.0, 0.0, 1.0]).all()
    listed = scenario.load(write(tmp_path, hyq_with_list_q0(sc.q0)))
    assert (listed.q0 == sc.q0).all()


def test_q0_in_another_joint_order_is_rejected_naming_the_joint_and_the_order(tmp_path):
    """A list q0 written legs first puts the arm's angles on the fingers and the right legs: rejected at load,
    naming the first joint out of its limits and the order q0 must follow, rather than failing in the planner on
    an empty joint box."""
    with pytest.raises(scenario.ScenarioError,
                       match=r"robot\.q0\[20\] = -0\.785 is outside the limits \[0, 0\.04\] of joint "
                             r"'panda_finger_joint1'; q0 lists the coordinates in the model's order: root_joint "
                             r"\(x y z, quaternion x y z w\), lf_haa_joint, .*lh_kfe_joint, panda_joint1, .*"
                             r"panda_finger_joint2, rf_haa_joint, .*rh_kfe_joint$"):
        scenario.load(write(tmp_path, hyq_with_list_q0(HYQ_LEGS_FIRST)))


@pytest.mark.parametrize("edit, message", [
    (("lf_haa_joint = -0.2\n", ""), r"robot\.q0 leaves out lf_haa_joint; a table names every joint with "
                                     r"coordinates: root_joint \(x y z, quaternion x y z w\), lf_haa_joint"),
    (("lf_haa_joint =", "lf_hip ="), r"robot\.q0 names 'lf_hip', not a joint with coordinates; they are root_joint"),
    (("lf_haa_joint = -0.2", "lf_haa_joint = [-0.2, 0.0]"), r"robot\.q0\.lf_haa_joint has 2 entries, expected 1$"),
    (("root_joint = [0.0, 0.0, 0.5775, 0.0, 0.0, 0.0, 1.0]", "root_joint = [0.0, 0.0, 0.5775]"),
     r"robot\.q0\.root_joint has 3 entries, expected 7 \(x y z, quaternion x y z w\)$"),
    (("panda_finger_joint1 = 0.001", "panda_finger_joint1 = -0.785"),
     r"robot\.q0\.panda_finger_joint1 = -0\.785 is outside its limits \[0, 0\.04\]$"),
    (("lf_haa_joint = -0.2", 'lf_haa_joint = "low"'),
     r"robot\.q0 must be a list of numbers .*, or a table of joint name = position .*'lf_haa_joint': 'low'"),
])
def test_q0_table_errors_name_the_joint(tmp_path, edit, message):
    text = open(os.path.join(EXAMPLES, "hyq_panda_wall.toml")).read()
    assert edit[0] in text
    with pytest.raises(scenario.ScenarioError, match=message):
        scenario.load(write(tmp_path, text.replace(*edit, 1)))


def test_q0_table_takes_a_continuous_joints_angle(tmp_path):
    """A continuous joint's entry in the table is its angle or its (cos, sin); both give the list's q."""
    text = open(os.path.join(EXAMPLES, "anymal_kinova_wall.toml")).read()
    sc = scenario.load(os.path.join(EXAMPLES, "anymal_kinova_wall.toml"))
    m = sc.model
    lines, continuous = [], 0
    for b in m.bodies:
        if not b.nq:
            continue
        value = sc.q0[b.idx_q:b.idx_q + b.nq]
        if b.joint_type == _core.JointType.Continuous:
            continuous += 1  # alternately by angle and by (cos, sin)
            value = [float(np.arctan2(value[1], value[0]))] if continuous % 2 else list(value)
        lines.append(f"{b.joint_name} = {float(value[0]) if len(value) == 1 else [float(x) for x in value]!r}")
    assert continuous == 3
    start = text.index("q0 = [")
    end = text.index("]", start) + 1
    tabled = text[:start] + text[end:].replace("\n[robot.arm]\n", "\n[robot.q0]\n" + "\n".join(lines) +
                                                "\n\n[robot.arm]\n", 1)
    assert "[robot.q0]" in tabled
    assert np.abs(scenario.load(write(tmp_path, tabled)).q0 - sc.q0).max() < 1e-15


def test_scenario_arm_errors_name_the_field_once(tmp_path):
    """An assembly error reaches the user as the file, robot.arm and the problem, once: not wrapped again as a
    robot.urdf error with the file named twice."""
    text = open(os.path.join(EXAMPLES, "anymal_ur5_wall.toml")).read()
    path = write(tmp_path, text.replace('prefix = "ur5_"\n', ""))
    with pytest.raises(scenario.ScenarioError) as e:
        scenario.load(path)
    assert str(e.value) == f"{path}: robot.arm: arm link 'base' is also in the base URDF; give a prefix"
    missing = write(tmp_path, text.replace("robots/ur_description/urdf/ur5_robot.urdf", "robots/none.urdf"))
    with pytest.raises(scenario.ScenarioError) as e:
        scenario.load(missing)
    assert str(e.value).startswith(f"{missing}: robot.arm.urdf 'robots/none.urdf' not found in package")
    assert str(e.value).count(missing) == 1


def test_arm_assembly_errors_name_the_problem():
    from legstiff import robots
    base = '<robot name="b"><link name="base"/></robot>'
    arm = '<robot name="a"><link name="base"/><link name="l1"/><joint name="j" type="fixed"><parent link="base"/>' \
          '<child link="l1"/></joint></robot>'
    with pytest.raises(robots.AssemblyError, match="arm link 'base' is also in the base URDF; give a prefix"):
        robots.attach(base, arm, "base")
    with pytest.raises(robots.AssemblyError, match="parent link 'torso' is not in the base URDF"):
        robots.attach(base, arm, "torso", prefix="arm_")
    xml = robots.attach(base, arm, "base", (0.1, 0, 0.2), prefix="arm_")
    assert 'name="arm_mount"' in xml and '<child link="arm_base"' in xml


def test_ctrl_c_exits_130_and_keeps_outputs_whole(tmp_path, monkeypatch):
    from legstiff import pipeline, report
    out = tmp_path / "run"
    out.mkdir()
    report.write_atomic(str(out / "summary.json"), '{"earlier": true}')
    assert [p.name for p in out.iterdir()] == ["summary.json"]  # no temporary file left behind

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "run", interrupted)
    assert cli.main(["reproduce", "--out", str(out), "--quiet"]) == 130
    assert json.load(open(out / "summary.json")) == {"earlier": True}


def test_rejected_inside_the_pipeline_exits_2_with_one_line(tmp_path, capsys):
    text = open(os.path.join(EXAMPLES, "paper.toml")).read().replace("duration = 0.6", "duration = 0.05")
    path = tmp_path / "squeezed.toml"
    path.write_text(text)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("legstiff: rejected before running (path_check)")


def test_public_steps_compose_into_what_run_tracks():
    """legstiff.plan -> legstiff.reference -> legstiff.controller, the steps `run` composes, reused by hand: the
    controller tracks the reference in legstiff's simulator and reaches the target, as `run` does."""
    import numpy as np

    import legstiff

    sc = scenario.paper()
    stance, plane, _, target = sc.build()
    minima = legstiff.plan(sc, stance, plane, target)
    sc_run, ref, path = legstiff.reference(sc, minima[0]["result"].q, stance, plane, target)
    assert path.feasible
    ctrl = legstiff.controller(sc_run, stance, plane)
    ctrl.set_reference(ref)
    log = legstiff.Simulator(sc.model, stance, plane, legstiff.SimulationSettings(
        duration=sc_run.sim_duration, time_step=sc_run.sim_step, control_rate=sc_run.rate)).run(
        sc.q0, np.zeros(sc.model.nv), ctrl)
    assert log.status == legstiff.SimulationStatus.COMPLETED
    assert np.linalg.norm(log.end_effector[log.samples - 1] - target) < 1e-3


def test_scenario_files_the_toml_parser_cannot_take_are_clear_errors(tmp_path, capsys):
    # Fuzzing found it: inline tables nested thousands deep made tomllib recurse past Python's limit, and
    # `legstiff run` ended in a RecursionError traceback. The seed is in the scenario corpus.
    seed = os.path.join(os.path.dirname(__file__), "..", "fuzz", "corpus", "scenario", "nested_inline_tables.toml")
    with pytest.raises(scenario.ScenarioError, match="nested too deeply"):
        scenario.load(seed)
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    assert cli.main(["run", str(deep), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert "nested too deeply" in capsys.readouterr().err
    latin1 = tmp_path / "latin1.toml"
    latin1.write_bytes(b"name = '\xe9'\n")
    with pytest.raises(scenario.ScenarioError, match="not UTF-8"):
        scenario.load(str(latin1))


def test_a_zero_urdf_effort_is_rejected_or_unbounded_on_request_and_named(tmp_path, b1_z1_path):
    # effort="0" is an actuator that can give no torque (Pinocchio's reading), never silently unbounded: an error
    # naming the joint, from the model and from a run (exit 2); on request unbounded, and Model.notes says so.
    text = open(b1_z1_path).read()
    i = text.index('name="FR_hip_joint"')
    j = text.index('effort="', i)
    k = text.index('"', j + len('effort="'))
    urdf = tmp_path / "b1.urdf"
    urdf.write_text(text[:j] + 'effort="0' + text[k:])
    with pytest.raises(ValueError, match=r"joint 'FR_hip_joint' has effort=\"0\""):
        legstiff.Model.from_urdf(str(urdf))
    m = legstiff.Model.from_urdf(str(urdf), unbounded_zero_effort=True)
    assert np.isinf(m.effort_limit[m.nv - m.na + m.actuated_joint_names().index("FR_hip_joint")])
    assert len(m.notes) == 1 and "FR_hip_joint" in m.notes[0] and "on request" in m.notes[0]
    doc = scenario.read_toml(os.path.join(EXAMPLES, "b1_z1_wall.toml"))
    doc["robot"].pop("urdf_package")
    doc["robot"]["urdf"] = str(urdf)
    with pytest.raises(scenario.ScenarioError, match=r"FR_hip_joint.*robot.unbounded_zero_effort = true"):
        scenario.from_dict(doc, EXAMPLES)
    doc["robot"]["unbounded_zero_effort"] = True
    assert "FR_hip_joint" in scenario.from_dict(doc, EXAMPLES).model.notes[0]
