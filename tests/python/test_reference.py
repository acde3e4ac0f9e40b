"""References that keep the feet planted and the force under control (the task-space reference), against the
joint-space quartic whose failure modes they fix; each number below is what the failure looked like."""
import copy
import os

import numpy as np
import pytest

import legstiff
from legstiff import pipeline, scenario, timing

EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples")


@pytest.fixture(scope="module")
def b1_wall():
    return scenario.load(f"{EXAMPLES}/b1_z1_wall.toml")


@pytest.fixture(scope="module")
def b1_runs(b1_wall):
    quartic = copy.copy(b1_wall)
    quartic.trajectory = "quartic"
    return pipeline.run(b1_wall), pipeline.run(quartic)


def test_task_space_is_the_default_of_run(b1_wall):
    assert b1_wall.trajectory == "task_space"
    assert scenario.paper().trajectory == "quartic"  # reproduce keeps the paper's method


def test_task_space_reference_stays_on_the_stance(b1_runs):
    ts, quartic = b1_runs
    # Measured by the constrained-dynamics code at every control sample of the reference, not by the reference.
    assert ts.reference["kind"] == "task_space"
    assert ts.reference["max_foot_drift_m"] <= 1e-9
    assert ts.reference["max_closure_velocity"] <= 1e-9
    assert ts.reference["max_closure_acceleration"] <= 1e-9
    # The joint-space quartic moved B1's feet 15.6 mm off their anchors along the path.
    assert 0.012 < quartic.reference["max_foot_drift_m"] < 0.02


def test_plane_force_never_overshoots(b1_runs, b1_wall):
    ts, quartic = b1_runs
    target = b1_wall.press_force
    assert ts.metrics["controller"]["plane_force_max_N"] <= 1.05 * target
    assert abs(ts.metrics["controller"]["plane_force_final_N"] - target) <= 0.02 * target
    assert ts.passed, [(c.name, c.value) for c in ts.claims if not c.passed]
    # The quartic pressed 56.7 N for the 20 N target.
    assert quartic.metrics["controller"]["plane_force_max_N"] > 2.5 * target


def test_paper_quartic_leaves_the_stance():
    sc = scenario.paper()
    stance, plane, _, target = sc.build()
    plan = legstiff.plan_final_configuration(sc.model, stance, plane, sc.end_effector,
                                             legstiff.PlannerTarget(target, None, ""), sc.q0,
                                             pipeline.planner_settings(sc))
    times = np.linspace(0.0, sc.trajectory_duration, 121)
    quartic = pipeline.reference_metrics(sc, stance, pipeline.make_reference(sc, stance, plane, plan.q, target), times)
    assert 0.035 < quartic["max_foot_drift_m"] < 0.045  # 39.6 mm
    ts = pipeline.reference_metrics(sc, stance, pipeline.make_reference(sc, stance, plane, plan.q, target,
                                                                        "task_space"), times)
    assert ts["max_foot_drift_m"] <= 1e-9 and ts["max_closure_acceleration"] <= 1e-9


def test_reference_between_control_samples_is_on_the_stance(b1_runs, b1_wall):
    ts, _ = b1_runs
    ref = ts.trajectory
    times = np.linspace(0.0013, ts.scenario.trajectory_duration - 0.0013, 97)  # off the storage grid
    off_grid = np.abs(times / ref.time_step - np.round(times / ref.time_step)) > 1e-3
    assert off_grid.sum() > 80
    m = pipeline.reference_metrics(ts.scenario, ts.stance, ref, times)
    assert m["max_foot_drift_m"] <= 1e-9 and m["max_closure_velocity"] <= 1e-9
    assert m["max_closure_acceleration"] <= 1e-9


def test_bounds_hold_at_every_rk4_step(b1_runs, b1_wall):
    ts, _ = b1_runs
    log = ts.logs["controller"]
    assert log.min_normal_force_step.shape == log.normal_force.shape
    assert log.min_normal_force_step.min() >= b1_wall.min_normal_force * (1 - 1e-6)
    assert log.max_friction_ratio_step.max() <= b1_wall.friction_ratio * (1 + 1e-6)
    # The step extremes are at least as wide as the samples' values, so they saw between the samples.
    assert (log.min_normal_force_step <= log.normal_force + 1e-12).all()


def test_infeasible_path_is_rejected_with_the_reason():
    sc = scenario.paper()
    sc.trajectory_duration = 0.05  # the paper's motion squeezed: friction and torques cannot follow
    with pytest.raises(pipeline.Rejected) as e:
        pipeline.run(sc)
    assert e.value.stage == "path_check"
    assert "binding:" in e.value.reason and "lengthen control.duration" in e.value.reason
    assert e.value.details["relaxed_intervals_s"]


def test_auto_duration_finds_the_shortest_feasible_timing():
    sc = scenario.paper()
    sc.trajectory, sc.trajectory_duration = "task_space", "auto"
    r = pipeline.run(sc)
    T = r.reference["duration_s"]
    tried = dict(r.reference["durations_tried"])
    assert r.reference["duration_auto"] and tried[T]
    # The shortest feasible duration found, every shorter one tried infeasible, the nearest within the search's
    # resolution; the run takes it with the documented slack for tracking error.
    t_star = min(d for d, ok in tried.items() if ok)
    shorter = [d for d in tried if d < t_star]
    assert shorter and not any(tried[d] for d in shorter)
    assert t_star - max(shorter) <= timing.AUTO_DURATION_RESOLUTION * t_star + 1e-12
    assert T == pytest.approx(timing.AUTO_DURATION_SLACK * t_star)
    assert r.passed, [(c.name, c.value) for c in r.claims if not c.passed]
    assert r.scenario.sim_duration >= T + timing.AUTO_SETTLE - 1e-12


def test_controller_recovers_from_a_push(b1_runs, b1_wall):
    """A shove on the base mid-run (a velocity kick of 0.5 m/s and 1 rad/s in the stance's free directions): the
    controller may relax for a while, then returns to OPTIMAL tracking, the target and the force."""
    ts, _ = b1_runs
    sc, m = ts.scenario, ts.scenario.model
    ctrl = legstiff.Controller(m, ts.stance, ts.plane, pipeline.controller_settings(sc, legstiff.ControllerMode.Qp))
    ctrl.set_reference(ts.trajectory)
    sim = legstiff.Simulator(m, ts.stance, ts.plane, legstiff.SimulationSettings(duration=3.0, control_rate=sc.rate))
    sim.reset(sc.q0, np.zeros(m.nv))
    data, cd = legstiff.Data(m), legstiff.ContactData(m, ts.stance)
    statuses, worst_error = [], 0.0
    for k in range(int(3.0 * sc.rate)):
        t = k / sc.rate
        if k == int(1.0 * sc.rate):
            legstiff.compute_constraint_terms(m, data, ts.stance, ts.plane, cd, sim.q, sim.v)
            C = ctrl.null_space_basis  # the kick keeps the feet planted: it lies in the null space of A
            kick = np.zeros(m.nv)
            kick[:3], kick[3:6] = [0.0, 0.5, 0.0], [1.0, 0.0, 0.0]
            sim.reset(sim.q, sim.v + C @ (C.T @ kick))
        out = ctrl.solve(sim.q, sim.v, *ts.trajectory.sample(t))
        statuses.append(out.status)
        if k > int(1.0 * sc.rate):
            worst_error = max(worst_error, np.linalg.norm(m.frame_position(sim.q, sc.end_effector) - ts.target))
        assert sim.advance(out.tau) == legstiff.SimulationStatus.COMPLETED, f"contact lost at t = {t:.3f} s"
    assert worst_error > 2e-3, "the push must move the end-effector off its target, or nothing recovered"
    assert all(s == legstiff.Status.OPTIMAL for s in statuses[-int(0.5 * sc.rate):]), statuses[-100:]
    r_D = m.frame_position(sim.q, sc.end_effector)
    assert np.linalg.norm(r_D - ts.target) < 1e-3
    assert abs(ts.plane.force(r_D) - sc.press_force) < 0.02 * sc.press_force


def test_final_posture_stays_within_reach_of_q0():
    """ANYmal C's URDF lets its knees turn +-3 pi. Without joint_travel the planner's cheapest posture for campaign
    variant 39 flipped the legs by 4-5 rad, and its reference ran at 3 rad/s: 28 of 100 variants then failed in
    closed loop. With the default travel of 1.5 rad every actuated joint stays within reach."""
    from legstiff import campaign
    sc = scenario.load(os.path.join(EXAMPLES, "anymal_ur5_wall.toml"))
    v, _ = campaign.variant(sc, 0, 39)
    stance, plane, _, target = v.build()
    act = slice(v.model.nq - v.model.na, v.model.nq)

    def travel(joint_travel):
        v.joint_travel = joint_travel
        minima, _ = pipeline.local_minima(v, stance, plane, target)
        return max(np.abs(c["result"].q[act] - v.q0[act]).max() for c in minima[:1])

    assert travel(1.5) <= 1.5 + 1e-9
    assert travel("none") > 3.0
