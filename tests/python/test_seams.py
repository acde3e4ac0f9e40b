"""Objects of two robots meet: each mismatch is an error naming both models, never an abort, a segfault or a
silent computation with another robot's frames (they used to be all three)."""
import numpy as np
import pytest

import legstiff
from scenes import b1_scene, paper_scene


@pytest.fixture(scope="module")
def scenes(b1_z1_path):
    return paper_scene(0.01), b1_scene(b1_z1_path, 0.01)


def test_controller_rejects_a_plane_of_another_robot(scenes):
    paper, b1 = scenes
    with pytest.raises(ValueError, match=r"compliant plane was built for model 'b1.*not for model 'paper_quadruped'"):
        legstiff.Controller(paper.model, paper.stance, b1.plane)


def test_controller_rejects_a_stance_of_another_robot(scenes):
    paper, b1 = scenes
    with pytest.raises(ValueError, match=r"stance was built for model 'paper_quadruped'"):
        legstiff.Controller(b1.model, paper.stance, b1.plane)
    with pytest.raises(ValueError, match="stance"):
        legstiff.Simulator(b1.model, paper.stance, b1.plane)


def test_reference_of_another_robot(scenes):
    paper, b1 = scenes
    traj = legstiff.PolynomialTrajectory(b1.model, b1.q0, b1.q0, 1.0)
    with pytest.raises(ValueError, match="reference was built for model 'b1"):
        traj.sample(0.5, paper.model)
    q, v, a = traj.sample(0.5)  # sized from the reference itself
    assert q.shape == (b1.model.nq,) and v.shape == (b1.model.nv,)
    ctrl = legstiff.Controller(paper.model, paper.stance, paper.plane)
    with pytest.raises(ValueError, match="reference"):
        ctrl.set_reference(traj)
    with pytest.raises(ValueError, match="reference"):
        legstiff.check_path(ctrl, traj, 0.0, 1.0, 5)


def test_free_functions_check_every_part(scenes):
    paper, b1 = scenes
    v = np.zeros(paper.model.nv)
    with pytest.raises(ValueError, match="data"):
        legstiff.compute_contact_maps(paper.model, b1.data, paper.stance, paper.plane, paper.cd, paper.q0, v)
    with pytest.raises(ValueError, match="contact data"):
        legstiff.forward_dynamics(paper.model, paper.data, paper.stance, paper.plane, b1.cd, paper.q0, v,
                                  np.zeros(paper.model.na))
    one_foot = legstiff.Stance.at_configuration(paper.model, paper.q0, ["E"])
    with pytest.raises(ValueError, match="stance of 2 feet, not for this one of 1"):
        legstiff.compute_constraint_terms(paper.model, paper.data, one_foot, None, paper.cd, paper.q0, v)


def test_same_description_loaded_twice_is_the_same_model(b1_z1_path):
    a = legstiff.Model.from_urdf(b1_z1_path, floating_base="spatial")
    b = legstiff.Model.from_urdf(b1_z1_path, floating_base="spatial")
    assert a.signature == b.signature
    q0 = a.neutral()
    q0[2] = 0.5
    stance = legstiff.Stance.at_configuration(a, q0, ["FR_foot", "FL_foot", "RR_foot", "RL_foot"])
    ctrl = legstiff.Controller(b, stance)  # built on a, used with b: the same robot, accepted
    assert ctrl.model().name == b.name and ctrl.stance().size == 4


def test_too_few_feet_to_fix_the_base_is_failed_not_optimal(scenes):
    """One point foot leaves the passive accelerations undetermined (A_o rank-deficient): FAILED, with the safe
    output, where it used to solve OPTIMAL on garbage."""
    paper, b1 = scenes
    for sc, feet in ((paper, ["E"]), (b1, ["FR_foot"]), (b1, ["FR_foot", "RL_foot"])):
        m = sc.model
        stance = legstiff.Stance.at_configuration(m, sc.q0, feet)
        out = legstiff.Controller(m, stance).solve(sc.q0, np.zeros(m.nv), sc.q0, np.zeros(m.nv), np.zeros(m.nv))
        assert out.status == legstiff.Status.FAILED, (m.name, feet)
        assert np.isfinite(out.tau).all()
    # Three B1 feet fix the base: solved.
    stance = legstiff.Stance.at_configuration(b1.model, b1.q0, ["FR_foot", "FL_foot", "RL_foot"])
    z = np.zeros(b1.model.nv)
    assert legstiff.Controller(b1.model, stance).solve(b1.q0, z, b1.q0, z, z).status != legstiff.Status.FAILED
