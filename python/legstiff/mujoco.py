"""MuJoCo as an independent engine: a scene built from any legstiff Model and scenario, and the closed loop run on
MuJoCo's measured state (``legstiff run --engine mujoco``). Needs the optional extra ``legstiff[mujoco]``.

The scene is generated from the Model itself (bodies, joint frames, axes and inertias), so a robot built in code
and one loaded from URDF go the same way. What legstiff does not model is left out: no joint limits, damping,
armature or actuator clamps. The feet are small frictional spheres centred on the foot frames; each touches only
its own ground plane, through the foot's normal. The compliant plane is a frictionless plate on a slide joint along
-n, with the plane's stiffness k, light damping and its weight compensated, so that its force is k times the
penetration, as in eq. (12).

Coordinates. MuJoCo orders joints depth first; legstiff keeps its own order. The maps are built by joint name
(`Scene.root_qpos`, `Scene.joint_q` and `Scene.joint_qpos`, `Scene.dof_index`). A spatial floating base differs
in convention: legstiff (like Pinocchio) stores the base quaternion as (x, y, z, w) and the linear velocity in the base frame; MuJoCo's free joint stores
(w, x, y, z) and the linear velocity in the world frame: v_mj = [R v_base; w; joints]. A continuous joint is
(cos, sin) in legstiff and an unlimited hinge angle in MuJoCo.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, List, Optional

import numpy as np

# The scene module sets MUJOCO_GL before MuJoCo is first imported.
from .mujoco_scene import (FOOT_CONTACTS, ROOT_JOINT, TIP_CONTACT, SceneOptions, _as3,  # noqa: F401 (re-exported)
                           scene_xml)
import mujoco as mj  # noqa: E402

from . import _core  # noqa: E402


class Scene:
    """A compiled MuJoCo scene with the coordinate maps to and from legstiff's (q, v)."""

    def __init__(self, model, stance, plane, options: SceneOptions = SceneOptions()):
        self.model, self.stance, self.plane, self.options = model, stance, plane, options
        self.xml = scene_xml(model, stance, plane, options)
        self.mj_model = mj.MjModel.from_xml_string(self.xml)
        self.mj_data = mj.MjData(self.mj_model)
        mm = self.mj_model
        self.spatial = model.floating_base == _core.FloatingBase.Spatial
        self.dof_index = np.zeros(model.nv, int)  # legstiff v index -> MuJoCo dof index
        self.root_qpos = np.zeros(0, int)         # the floating base's qpos indices, in MuJoCo's order
        joint_q, joint_qpos, continuous = [], [], []  # per joint below the root: its first q index, its qpos index
        for body in model.bodies:
            if body.nv == 0:
                continue
            name = body.joint_name if body.parent >= 0 else ROOT_JOINT if self.spatial else f"{ROOT_JOINT}_0"
            j = mj.mj_name2id(mm, mj.mjtObj.mjOBJ_JOINT, name)
            self.dof_index[body.idx_v:body.idx_v + body.nv] = mm.jnt_dofadr[j] + np.arange(body.nv)
            if body.parent < 0:
                self.root_qpos = mm.jnt_qposadr[j] + np.arange(body.nq)
            else:
                joint_q.append(body.idx_q)
                joint_qpos.append(mm.jnt_qposadr[j])
                continuous.append(body.joint_type == _core.JointType.Continuous)  # (cos, sin) <-> one hinge angle
        self.joint_q, self.joint_qpos = np.array(joint_q, int), np.array(joint_qpos, int)
        self._continuous = np.array(continuous, bool)
        self.actuated_dofs = self.dof_index[model.nv - model.na:]
        self.foot_geoms = [mj.mj_name2id(mm, mj.mjtObj.mjOBJ_GEOM, f"foot_{i}") for i in range(stance.size)]
        self.ground_geoms = [mj.mj_name2id(mm, mj.mjtObj.mjOBJ_GEOM, f"ground_{i}") for i in range(stance.size)]
        self.foot_sites = [mj.mj_name2id(mm, mj.mjtObj.mjOBJ_SITE, f"foot_{i}") for i in range(stance.size)]
        self.tip_geom = mj.mj_name2id(mm, mj.mjtObj.mjOBJ_GEOM, "tip") if plane is not None else -1
        self.tip_site = mj.mj_name2id(mm, mj.mjtObj.mjOBJ_SITE, "tip") if plane is not None else -1
        self.plate_joint = mj.mj_name2id(mm, mj.mjtObj.mjOBJ_JOINT, "plate") if plane is not None else -1

    # --- coordinates -------------------------------------------------------------------------------------------
    def _base_rotation(self, q) -> np.ndarray:
        x, y, z, w = q[3:7]
        R = np.zeros(9)
        mj.mju_quat2Mat(R, np.array([w, x, y, z]) / math.sqrt(w * w + x * x + y * y + z * z))
        return R.reshape(3, 3)

    def velocity_map(self, q) -> np.ndarray:
        """T with v_mj[dof_index] = T v: the identity but for the free joint's linear part, R."""
        T = np.eye(self.model.nv)
        if self.spatial:
            T[:3, :3] = self._base_rotation(q)
        return T

    def set_state(self, q, v) -> None:
        """Writes legstiff's (q, v) into the MuJoCo state (the plate at rest, unpressed)."""
        d = self.mj_data
        q, v = np.asarray(q, float), np.asarray(v, float)
        if self.spatial:
            d.qpos[self.root_qpos] = [q[0], q[1], q[2], q[6], q[3], q[4], q[5]]
        else:
            d.qpos[self.root_qpos] = q[:len(self.root_qpos)]
        angles = q[self.joint_q].copy()
        c = self.joint_q[self._continuous]
        angles[self._continuous] = np.arctan2(q[c + 1], q[c])
        d.qpos[self.joint_qpos] = angles
        d.qvel[self.dof_index] = self.velocity_map(q) @ v
        if self.plate_joint >= 0:
            d.qpos[self.mj_model.jnt_qposadr[self.plate_joint]] = 0.0
            d.qvel[self.mj_model.jnt_dofadr[self.plate_joint]] = 0.0
        mj.mj_forward(self.mj_model, d)

    def state(self):
        """legstiff's (q, v) from the MuJoCo state."""
        d = self.mj_data
        q = np.zeros(self.model.nq)
        if self.spatial:
            px, py, pz, w, x, y, z = d.qpos[self.root_qpos]
            q[:7] = [px, py, pz, x, y, z, w]
        else:
            q[:len(self.root_qpos)] = d.qpos[self.root_qpos]
        angles = d.qpos[self.joint_qpos]
        q[self.joint_q] = np.where(self._continuous, np.cos(angles), angles)
        c = self.joint_q[self._continuous]
        q[c + 1] = np.sin(angles[self._continuous])
        v = np.linalg.solve(self.velocity_map(q), d.qvel[self.dof_index]) if self.spatial else d.qvel[self.dof_index]
        return q, np.array(v)

    def dynamics(self, q, v):
        """(M, h) of MuJoCo at legstiff's (q, v), in legstiff's coordinates: M = T^T M_mj T and
        h = T^T (h_mj + M_mj dT v), where dT v = [R (w x v_base); 0] for a spatial base."""
        self.set_state(q, v)
        mm, d = self.mj_model, self.mj_data
        M_full = np.zeros((mm.nv, mm.nv))
        mj.mj_fullM(mm, d, M_full)
        idx = self.dof_index
        M_mj, h_mj = M_full[np.ix_(idx, idx)], d.qfrc_bias[idx].copy()
        T = self.velocity_map(q)
        dTv = np.zeros(self.model.nv)
        if self.spatial:
            dTv[:3] = T[:3, :3] @ np.cross(v[3:6], v[:3])
        return T.T @ M_mj @ T, T.T @ (h_mj + M_mj @ dTv)

    # --- measurements -------------------------------------------------------------------------------------------
    def contact_forces(self):
        """Per foot (N, |f_t|) summed over its contacts, and the plate's force on the tip (3,), N, world."""
        mm, d = self.mj_model, self.mj_data
        s = self.stance.size
        N, ft = np.zeros(s), np.zeros((s, 3))
        tip = np.zeros(3)
        f6 = np.zeros(6)
        foot_of = {g: i for i, g in enumerate(self.foot_geoms)}
        for c in range(d.ncon):
            con = d.contact[c]
            mj.mj_contactForce(mm, d, c, f6)
            g1, g2 = con.geom1, con.geom2
            frame = con.frame.reshape(3, 3)
            if self.tip_geom in (g1, g2):
                # frame[0] points from geom1 to geom2; the force on the tip pushes it off the plate.
                tip += f6[0] * frame[0] * (1.0 if g2 == self.tip_geom else -1.0)
                continue
            i = foot_of.get(g1, foot_of.get(g2))
            if i is None:
                continue
            N[i] += f6[0]
            ft[i] += f6[1] * frame[1] + f6[2] * frame[2]
        return N, np.linalg.norm(ft, axis=1), tip

    def foot_contact_velocity(self, i: int) -> np.ndarray:
        """Velocity of the foot's material point at its contact: the point MuJoCo places mid-penetration, or the
        sphere's lowest point when out of contact. Its tangential part is the sliding velocity; rolling, which moves
        the sphere's centre by the penetration times the shank's rotation (a millimetre on soft ground), is out."""
        mm, d = self.mj_model, self.mj_data
        v6 = np.zeros(6)
        mj.mj_objectVelocity(mm, d, mj.mjtObj.mjOBJ_SITE, self.foot_sites[i], v6, 0)
        centre = d.site_xpos[self.foot_sites[i]]
        point = centre - self.options.foot_radius * _as3(self.stance.feet[i].normal)
        g = self.foot_geoms[i]
        for c in range(d.ncon):
            con = d.contact[c]
            if g in (con.geom1, con.geom2):
                point = con.pos
                break
        return v6[3:] + np.cross(v6[:3], point - centre)

    def lift_margin(self, N: np.ndarray) -> np.ndarray:
        """Per foot, N - D a_n (N), with N from contact_forces(), all from MuJoCo: the load beyond what keeps the foot down in its soft contact.
        MuJoCo drives J qacc, not J qacc + Jdot qvel, to the contact's reference acceleration, so a foot whose
        velocity-product acceleration along the normal, a_n = n^T Jdot qvel (> 0 away from the ground), exceeds
        N / D, D = 1/R of its normal row, comes to rest above the ground and lifts off although loaded. NaN out of
        contact."""
        mm, d = self.mj_model, self.mj_data
        out = np.full(self.stance.size, np.nan)
        jacp = np.zeros((3, mm.nv))
        for c in range(d.ncon):
            con = d.contact[c]
            for i, g in enumerate(self.foot_geoms):
                if g in (con.geom1, con.geom2):
                    mj.mj_jacDot(mm, d, jacp, None, d.site_xpos[self.foot_sites[i]], mm.geom_bodyid[g])
                    a_n = _as3(self.stance.feet[i].normal) @ (jacp @ d.qvel)
                    out[i] = N[i] - d.efc_D[con.efc_address] * a_n
        return out

    def plate_displacement(self) -> float:
        return float(self.mj_data.qpos[self.mj_model.jnt_qposadr[self.plate_joint]]) if self.plate_joint >= 0 else 0.0

    def apply_torques(self, tau) -> None:
        self.mj_data.qfrc_applied[:] = 0.0
        self.mj_data.qfrc_applied[self.actuated_dofs] = tau


def check_dynamics(scene: Scene, samples: int = 5, seed: int = 0) -> Dict[str, float]:
    """Largest |M_mj - M| and |h_mj - h| (relative to max(1, |.|)) at random states, legstiff's the reference."""
    m = scene.model
    rng = np.random.default_rng(seed)
    data = _core.Data(m)
    err_M = err_h = 0.0
    for _ in range(samples):
        q = np.array(m.integrate_joints(m.neutral(), rng.uniform(-1.0, 1.0, m.na)))  # on the joints' manifold
        if scene.spatial:
            quat = rng.normal(size=4)
            q[3:7] = quat / np.linalg.norm(quat)
            q[:3] = rng.uniform(-0.5, 0.5, 3)
        elif m.nv > m.na:
            q[:m.nv - m.na] = rng.uniform(-0.5, 0.5, m.nv - m.na)
        v = rng.uniform(-1.0, 1.0, m.nv)
        M_mj, h_mj = scene.dynamics(q, v)
        _core.compute_all_terms(m, data, q, v)
        M, h = np.array(data.M), np.array(data.nle)
        err_M = max(err_M, float(np.abs(M_mj - M).max() / max(1.0, np.abs(M).max())))
        err_h = max(err_h, float(np.abs(h_mj - h).max() / max(1.0, np.abs(h).max())))
    return {"mass_matrix": err_M, "bias_forces": err_h}


@dataclass
class MujocoLog:
    """Per control sample (t, q, tau, status, end-effector) and per MuJoCo step (forces, slip) records."""

    t: np.ndarray                 # control sample times (s), 0 = start of the reference
    q: np.ndarray                 # measured configuration at each sample (samples x nq)
    tau: np.ndarray               # applied torques (samples x na)
    status: List[str]             # controller status names
    end_effector: np.ndarray      # measured end-effector position (samples x 3)
    step_t: np.ndarray            # MuJoCo step times (s)
    normal_force: np.ndarray      # per foot N at each step (steps x s)
    friction_ratio: np.ndarray    # per foot |f_t|/N at each step, 0 out of contact (steps x s)
    slip: np.ndarray              # per foot tangential travel of the contact point since t = 0, rolling out (m)
    plate_force: np.ndarray       # the tip's normal force on the plate at each step (N)
    plate_displacement: np.ndarray  # the plate's travel into the wall (m)
    height: np.ndarray            # per foot, the sphere centre's height over its anchor along the normal (steps x s, m):
                                  # > 0 is off the ground
    ee_offset: np.ndarray         # the controller's end-effector correction at each sample (samples x 3, m)
    plane_stiffness: np.ndarray   # k of the controller's plane model at each sample (the estimate when on), N/m
    lift_margin: np.ndarray       # per foot N - D a_n at each step (steps x s, N; NaN out of contact): < 0 lifts it
    diverged_at: Optional[float] = None  # when MuJoCo found its accelerations non-finite (it resets its state
                                         # then): the run stops there; None when it stayed stable


def simulate(scene: Scene, controller, reference, duration: float, rate: float, q0, settle: float = 0.2,
             measure_force: bool = True, progress=None) -> MujocoLog:
    """Closed loop on MuJoCo's measured state: every 1/rate s the controller reads (q, v) from MuJoCo and its
    torques are held (zero-order hold) over the MuJoCo steps until the next sample. For `settle` s before t = 0
    the reference is held at its start, so that the robot first comes to rest on its (compliant) feet. With
    `measure_force`, the controller reads the plate's force on the tip as a force sensor would."""
    mm, d = scene.mj_model, scene.mj_data
    dt = mm.opt.timestep
    sub = int(round(1.0 / (rate * dt)))
    if sub < 1 or abs(sub * dt * rate - 1.0) > 1e-6:
        raise ValueError(f"control period 1/{rate:g} s is not a whole number of MuJoCo steps of {dt:g} s")
    m = scene.model
    scene.set_state(q0, np.zeros(m.nv))
    n_settle, n_run = int(round(settle / dt / sub)) * sub, int(round(duration / dt))
    s = scene.stance.size
    normals = [_as3(f.normal) for f in scene.stance.feet]
    ts, qs, taus, status, ees, offsets, ks = [], [], [], [], [], [], []
    rec = {k: [] for k in ("t", "N", "ratio", "plate", "disp", "height", "margin")}
    anchors = [_as3(f.anchor) for f in scene.stance.feet]
    slip = np.zeros((s, 3))
    slips = []
    tau = np.zeros(m.na)
    force_sensor = None
    diverged = None
    bad_qacc = d.warning[mj.mjtWarning.mjWARN_BADQACC].number
    ee = scene.plane.frame_name if scene.plane is not None else None
    for k in range(-n_settle, n_run):
        t = k * dt
        if (k + n_settle) % sub == 0:
            q, v = scene.state()
            q_des, v_des, a_des = reference.sample(max(t, 0.0))
            out = controller.solve(q, v, q_des, v_des, a_des, force_sensor)
            tau = np.array(out.tau)
            if t >= 0.0:
                ts.append(t), qs.append(q), taus.append(tau), status.append(out.status.name)
                ees.append(m.frame_position(q, ee) if ee else np.zeros(3))
                offsets.append(np.array(out.diagnostics.ee_offset)), ks.append(out.diagnostics.plane_stiffness)
            if progress and t >= 0.0 and (k // sub) % 50 == 0:
                progress(t / duration)
        scene.apply_torques(tau)
        mj.mj_step(mm, d)
        if d.warning[mj.mjtWarning.mjWARN_BADQACC].number > bad_qacc:
            diverged = t
            break
        N, ft, tip = scene.contact_forces()
        force_sensor = tip if measure_force else None
        if t < 0.0:
            continue
        for i in range(s):
            vc = scene.foot_contact_velocity(i)
            slip[i] += dt * (vc - normals[i] * (normals[i] @ vc))
        rec["t"].append(t + dt), rec["N"].append(N), rec["plate"].append(float(np.linalg.norm(tip)))
        rec["disp"].append(scene.plate_displacement())
        rec["height"].append([normals[i] @ (d.site_xpos[scene.foot_sites[i]] - anchors[i]) for i in range(s)])
        rec["ratio"].append(np.divide(ft, N, out=np.zeros(s), where=N > 0))
        rec["margin"].append(scene.lift_margin(N))
        slips.append(np.linalg.norm(slip, axis=1))
    per_foot = {k: np.array(rec[k]).reshape(-1, s) for k in ("N", "ratio", "height", "margin")}
    per_foot["slip"] = np.array(slips).reshape(-1, s)  # (0, s) when it diverged in the settle
    return MujocoLog(np.array(ts), np.array(qs).reshape(-1, m.nq), np.array(taus).reshape(-1, m.na), status,
                     np.array(ees).reshape(-1, 3), np.array(rec["t"]), per_foot["N"], per_foot["ratio"],
                     per_foot["slip"], np.array(rec["plate"]), np.array(rec["disp"]), per_foot["height"],
                     np.array(offsets).reshape(-1, 3), np.array(ks), per_foot["margin"], diverged)


def _min_finite(x) -> float:
    x = x[np.isfinite(x)]
    return float(x.min()) if x.size else float("nan")


def metrics(log: MujocoLog, feet: List[str], target, press_force: float) -> dict:
    """The measurements the claims are checked on."""
    if len(log.step_t) == 0:  # diverged before the reference started: nothing measured, every figure NaN
        nan = float("nan")
        per_foot = {f: nan for f in feet}
        return {"plate_force_final_N": nan, "plate_force_error": nan, "plate_force_max_N": nan,
                "final_position_error_m": nan, "max_foot_slip_m": per_foot, "out_of_contact_fraction": per_foot,
                "max_lift_m": per_foot, "max_sink_m": per_foot, "min_lift_margin_N": per_foot,
                "min_normal_force_N": per_foot,
                "max_friction_ratio": per_foot, "p995_friction_ratio": per_foot, "max_abs_torque_Nm": nan,
                "status_counts": {}, "steps": 0, "diverged_at_s": log.diverged_at}
    out_of_contact = log.normal_force <= 0.0
    ratio = log.friction_ratio
    counts: Dict[str, int] = {}
    for st in log.status:
        counts[st] = counts.get(st, 0) + 1
    return {
        "plate_force_final_N": float(log.plate_force[-1]),
        "plate_force_error": float(log.plate_force[-1] / press_force - 1.0),
        "plate_force_max_N": float(log.plate_force.max()),
        "final_position_error_m": float(np.linalg.norm(log.end_effector[-1] - target)),
        "max_foot_slip_m": {f: float(log.slip[:, i].max()) for i, f in enumerate(feet)},
        "out_of_contact_fraction": {f: float(out_of_contact[:, i].mean()) for i, f in enumerate(feet)},
        # How far a foot rose off the ground at worst, and how deep it sank (m): lift-off is a height.
        "max_lift_m": {f: float(max(0.0, log.height[:, i].max())) for i, f in enumerate(feet)},
        "max_sink_m": {f: float(max(0.0, -log.height[:, i].min())) for i, f in enumerate(feet)},
        # The smallest N - D a_n in contact: below 0 MuJoCo's contact model itself lifts the foot (see lift_margin).
        "min_lift_margin_N": {f: _min_finite(log.lift_margin[:, i]) for i, f in enumerate(feet)},
        "min_normal_force_N": {f: float(log.normal_force[:, i].min()) for i, f in enumerate(feet)},
        "max_friction_ratio": {f: float(ratio[:, i].max()) for i, f in enumerate(feet)},
        "p995_friction_ratio": {f: float(np.percentile(ratio[:, i], 99.5)) for i, f in enumerate(feet)},
        "max_abs_torque_Nm": float(np.abs(log.tau).max()),
        "status_counts": counts,
        "steps": int(len(log.step_t)),
        "diverged_at_s": log.diverged_at,
    }
