"""Scenes shared by the tests: the paper's robot on its two feet with its plane, and B1+Z1 on four feet."""
import numpy as np

import legstiff

PAPER_NORMAL = np.array([-np.cos(np.pi / 6), -np.sin(np.pi / 6)])
B1_FEET = ["FR_foot", "FL_foot", "RR_foot", "RL_foot"]
B1_STAND = {"FR_thigh_joint": 0.8, "FL_thigh_joint": 0.8, "RR_thigh_joint": 0.8, "RL_thigh_joint": 0.8,
            "FR_calf_joint": -1.5, "FL_calf_joint": -1.5, "RR_calf_joint": -1.5, "RL_calf_joint": -1.5,
            "joint2": 1.2, "joint3": -1.0}


class Scene:
    def __init__(self, model, q0, feet, ee, normal, depth=0.0, stiffness=1000.0):
        self.model, self.q0 = model, np.asarray(q0, float)
        self.stance = legstiff.Stance.at_configuration(model, self.q0, feet)
        r0 = model.frame_position(self.q0, ee)
        n = np.asarray(normal, float)
        n3 = np.r_[n, 0.0] if n.size == 2 else n
        n3 = n3 / np.linalg.norm(n3)
        # depth > 0 puts the plane so that D starts that far inside the environment.
        self.plane = legstiff.CompliantPlane(model, ee, r0 + depth * n3, n3, stiffness)
        self.data = legstiff.Data(model)
        self.cd = legstiff.ContactData(model, self.stance)

    @property
    def selector(self):
        m = self.model
        return np.vstack([np.zeros((m.nv - m.na, m.na)), np.eye(m.na)])


def paper_scene(depth=0.0):
    m = legstiff.models.paper_quadruped()
    return Scene(m, legstiff.models.paper_quadruped_q0(), ["E", "F"], "D", PAPER_NORMAL, depth)


def b1_stand_q(model):
    q = model.neutral()
    q[2] = 0.5
    names = model.joint_names()
    for j, val in B1_STAND.items():
        q[7 + names.index(j) - 1] = val
    return q


def b1_scene(path, depth=0.0):
    m = legstiff.Model.from_urdf(path, floating_base="spatial")
    return Scene(m, b1_stand_q(m), B1_FEET, "gripperMover", [-1.0, 0.2, 0.1], depth)
