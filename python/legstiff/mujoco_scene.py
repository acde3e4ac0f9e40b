"""The MJCF of a legstiff scene: the robot built from its Model (bodies, joint frames, axes, inertias), point feet on
their own grounds, and the compliant plate; with the contact impedances the closed loop in MuJoCo relies on."""
from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Dict, List

import numpy as np

# Headless by default: offscreen rendering (--video) through EGL unless the user chose another backend.
os.environ.setdefault("MUJOCO_GL", "egl")
try:
    import mujoco as mj
except ImportError as e:  # pragma: no cover - the message is the point
    raise ImportError("legstiff.mujoco needs MuJoCo: pip install 'legstiff[mujoco]' (PyPI mujoco)") from e

from . import _core

# Foot contact impedance (solref, solimp). MuJoCo drives the contact's J qacc, without Jdot v, to its reference
# acceleration, so a foot whose velocity-product acceleration along the normal, a_n, exceeds N / D (D = 1/R of the
# normal row, d/(1-d) over the inverse effective mass) comes to rest above the ground and lifts off although loaded
# (Scene.lift_margin measures N - D a_n). 'stiff': a 4 ms time constant, and an impedance d that rises from 0.6 at
# the surface, where a small D keeps a loaded foot down, to 0.99 within 30 um, where a large one holds the load and
# friction: 20 to 30 um of sinking under load. With d = 0.99 at the surface, the paper's feet lifted on 1.4% of
# steps, at a_n up to 2.9 m/s^2 and N / D down to 0.2 m/s^2. 'default': MuJoCo's own (0.02 s, 0.9/0.95), far
# softer, as a real foot pad is.
FOOT_CONTACTS = {"stiff": ("0.004 1", "0.6 0.99 0.00003"), "default": ("0.02 1", "0.9 0.95 0.001")}
# The tip-plate contact is the stiff one too, so that the plate's spring is nearly all of the environment's
# compliance. With d = 0.99 at the surface a lightly pressed tip sliding on the plate lifted off it for a step and
# hit it again, as the feet did: one-step force spikes of up to 1.4x.
TIP_CONTACT = FOOT_CONTACTS["stiff"]
ROOT_JOINT = "root_joint"
_FOOT_BITS = 30  # contype bits 0..29 pair each foot with its own ground; bit 30 pairs the tip with the plate
_TIP_BIT = 1 << 30


@dataclass
class SceneOptions:
    """How the MuJoCo scene is built."""

    timestep: float = 5e-4          # MuJoCo step (s); 0.5 ms keeps stiff contacts stable
    foot_radius: float = 1e-4       # radius of the point-foot spheres (m); rolling moves the contact by r dtheta
    foot_contact: str = "stiff"     # 'stiff' or 'default' (MuJoCo's impedance); see FOOT_CONTACTS
    tip_radius: float = 1e-4        # radius of the end-effector sphere (m)
    plate_mass: float = 0.05        # mass of the compliant plate (kg), its weight compensated
    plate_damping: float = 1.0      # damping of the plate's slide joint (N s/m): settles it, 1% of k at 1 cm/s
    noslip_iterations: int = 20     # MuJoCo's no-slip solver passes: holds a static foot without creep
    impratio: float = 100.0         # friction-to-normal impedance ratio of elliptic cones
    stick_radius: float = 0.015     # radius of the visual sticks drawn along the links (m)
    visual_meshes: tuple = ()       # the URDF's meshes MuJoCo reads (legstiff.urdf_visuals), drawn, never colliding
    balance_inertia: bool = False   # let MuJoCo balance a body that breaks A + B >= C (its balanceinertia: the
                                    # three moments become their mean), which changes that body against the Model


def _vec(x) -> str:
    return " ".join(f"{float(v):.17g}" for v in np.ravel(x))


def _as3(x) -> np.ndarray:
    """A point or direction of a planar model (x, y) in 3-D."""
    x = np.asarray(x, float).ravel()
    return np.r_[x, np.zeros(3 - x.size)]


def _quat_wxyz(R) -> np.ndarray:
    q = np.zeros(4)
    mj.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def _zaxis_quat(n) -> np.ndarray:
    """A rotation whose z axis is n."""
    n = np.asarray(n, float) / np.linalg.norm(n)
    t = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(t, n)
    x /= np.linalg.norm(x)
    return _quat_wxyz(np.column_stack([x, np.cross(n, x), n]))


def _inertial(parent: ET.Element, inertia, body_name: str, balance: bool) -> None:
    m = max(float(inertia.mass), 1e-12)
    I = np.asarray(inertia.rotational, float)
    moments = np.linalg.eigvalsh(0.5 * (I + I.T))
    if not balance and _core.breaks_triangle_inequality(I):  # the Model's rule, which notes the same bodies
        listed = ", ".join(f"{v:.3g}" for v in moments)
        raise ValueError(f"body '{body_name}': principal moments ({listed}) kg m^2 break the triangle inequality "
                         "A + B >= C, which no rigid body has and MuJoCo rejects; SceneOptions(balance_inertia=True) "
                         "lets MuJoCo balance them (their mean), and that body then differs from the Model's")
    # MuJoCo requires positive masses and inertias on moving bodies; a massless link gets negligible ones
    # (a planar model's links have none about x and y): pad by a negligible 1e-12 kg m^2.
    if not np.all(moments > 1e-12):
        I = I + 1e-12 * np.eye(3)
    ET.SubElement(parent, "inertial", pos=_vec(inertia.com), mass=f"{m:.17g}",
                  fullinertia=_vec([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]))


def _frame_point(model, name: str):
    """(body index, position in the body frame) of a named frame."""
    for f in model.frames:
        if f.name == name:
            return f.body, np.asarray(f.placement.p, float)
    raise ValueError(f"frame '{name}' is not in model '{model.name}'")


def scene_xml(model, stance, plane, options: SceneOptions = SceneOptions()) -> str:
    """MJCF of the robot on its feet in front of the compliant plate. `stance` gives the feet (frames, anchors,
    normals, mu); `plane` the plate (may be None: no plate)."""
    if options.foot_contact not in FOOT_CONTACTS:
        raise ValueError(f"foot_contact must be one of {sorted(FOOT_CONTACTS)}, got '{options.foot_contact}'")
    if stance.size > _FOOT_BITS:
        raise ValueError(f"the scene pairs at most {_FOOT_BITS} feet with their grounds, got {stance.size}")
    root = ET.Element("mujoco", model=model.name)
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true",
                  balanceinertia="true" if options.balance_inertia else "false")
    ET.SubElement(root, "option", timestep=f"{options.timestep:.17g}", gravity=_vec(model.gravity),
                  cone="elliptic", impratio=f"{options.impratio:g}",
                  noslip_iterations=str(options.noslip_iterations))
    ET.SubElement(root, "visual").append(ET.Element("global", offwidth="1280", offheight="720"))
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "light", pos="0 0 3", dir="0 0 -1", directional="true")
    foot_ref, foot_imp = FOOT_CONTACTS[options.foot_contact]

    feet_on_body: Dict[int, List[tuple]] = {}
    for i, foot in enumerate(stance.feet):
        body, p = _frame_point(model, foot.frame_name)
        feet_on_body.setdefault(body, []).append((i, foot, p))

    # Sticks also to the feet and the end-effector, which are frames below their last joint.
    visual_frames = {f.frame_name for f in stance.feet} | ({plane.frame_name} if plane is not None else set())
    bodies = model.bodies
    elems: Dict[int, ET.Element] = {}
    for b, body in enumerate(bodies):
        parent = world if body.parent < 0 else elems[body.parent]
        e = ET.SubElement(parent, "body", name=body.name, pos=_vec(body.placement.p),
                          quat=_vec(_quat_wxyz(body.placement.R)))
        elems[b] = e
        jt = body.joint_type
        if b == 0:
            if model.floating_base == _core.FloatingBase.Spatial:
                ET.SubElement(e, "freejoint", name=ROOT_JOINT)
            elif model.floating_base == _core.FloatingBase.Planar:
                for k, (kind, axis) in enumerate([("slide", "1 0 0"), ("slide", "0 1 0"), ("hinge", "0 0 1")]):
                    ET.SubElement(e, "joint", name=f"{ROOT_JOINT}_{k}", type=kind, axis=axis)
        elif jt in (_core.JointType.Revolute, _core.JointType.Continuous, _core.JointType.Prismatic):
            ET.SubElement(e, "joint", name=body.joint_name, axis=_vec(body.axis),
                          type="slide" if jt == _core.JointType.Prismatic else "hinge")
        _inertial(e, body.inertia, body.name, options.balance_inertia)
        if body.parent >= 0:
            # A visual stick from the parent's origin to this joint (no collisions, no mass): any model gets a
            # picture, also one built in code; MuJoCo reads none of the COLLADA meshes of B1 and ANYmal.
            p = np.asarray(body.placement.p, float)
            if np.linalg.norm(p) > 1e-6:
                ET.SubElement(elems[body.parent], "geom", type="capsule", fromto=_vec(np.r_[np.zeros(3), p]),
                              size=f"{options.stick_radius:g}", contype="0", conaffinity="0", group="1",
                              rgba="0.25 0.3 0.4 1")
        for f in model.frames:
            if f.body == b and f.name != body.name and np.linalg.norm(f.placement.p) > 1e-6 and \
                    f.name in visual_frames:
                ET.SubElement(e, "geom", type="capsule", fromto=_vec(np.r_[np.zeros(3), f.placement.p]),
                              size=f"{options.stick_radius:g}", contype="0", conaffinity="0", group="1",
                              rgba="0.25 0.3 0.4 1")
        for i, foot, p in feet_on_body.get(b, []):
            ET.SubElement(e, "geom", name=f"foot_{i}", type="sphere", size=f"{options.foot_radius:.17g}",
                          pos=_vec(p), contype=str(1 << i), conaffinity="0", condim="3",
                          friction=f"{foot.friction_coefficient:.17g} 0 0", solref=foot_ref, solimp=foot_imp,
                          rgba="1 0.3 0.2 1")
            ET.SubElement(e, "site", name=f"foot_{i}", pos=_vec(p), size="0.01")
    if options.visual_meshes:
        asset = ET.SubElement(root, "asset")
        for k, vm in enumerate(options.visual_meshes):
            ET.SubElement(asset, "mesh", name=f"visual_{k}", file=vm.file, scale=_vec(vm.scale))
            ET.SubElement(elems[vm.body], "geom", type="mesh", mesh=f"visual_{k}", pos=_vec(vm.position),
                          quat=_vec(_quat_wxyz(np.reshape(vm.rotation, (3, 3)))), contype="0", conaffinity="0",
                          group="1", rgba="0.55 0.6 0.7 1")
    for i, foot in enumerate(stance.feet):
        n = _as3(foot.normal)
        # Each ground plane passes one radius below its anchor, so the sphere centre sits on the anchor.
        ET.SubElement(world, "geom", name=f"ground_{i}", type="plane", size="0 0 1",
                      pos=_vec(_as3(foot.anchor) - options.foot_radius * n), quat=_vec(_zaxis_quat(n)),
                      contype="0", conaffinity=str(1 << i), condim="3",
                      friction=f"{foot.friction_coefficient:.17g} 0 0", solref=foot_ref, solimp=foot_imp, rgba="0.6 0.6 0.6 0.3")
    if plane is not None:
        b, p = _frame_point(model, plane.frame_name)
        ET.SubElement(elems[b], "geom", name="tip", type="sphere", size=f"{options.tip_radius:.17g}", pos=_vec(p),
                      contype=str(_TIP_BIT), conaffinity="0", condim="1", solref=TIP_CONTACT[0],
                      solimp=TIP_CONTACT[1], rgba="0.2 0.4 1 1")
        ET.SubElement(elems[b], "site", name="tip", pos=_vec(p), size="0.01")
        n = _as3(plane.normal)
        half = 0.005
        plate = ET.SubElement(world, "body", name="plate", gravcomp="1",
                              pos=_vec(_as3(plane.point) - (options.tip_radius + half) * n),
                              quat=_vec(_zaxis_quat(n)))
        # Along -n (into the wall) in the plate's frame, whose z axis is n: positive = pressed in.
        ET.SubElement(plate, "joint", name="plate", type="slide", axis="0 0 -1", stiffness=f"{plane.stiffness:.17g}",
                      damping=f"{options.plate_damping:.17g}")
        ET.SubElement(plate, "inertial", pos="0 0 0", mass=f"{options.plate_mass:.17g}", diaginertia="1e-4 1e-4 1e-4")
        ET.SubElement(plate, "geom", name="plate", type="box", size=f"0.2 0.2 {half}", contype="0",
                      conaffinity=str(_TIP_BIT), condim="1", solref=TIP_CONTACT[0], solimp=TIP_CONTACT[1],
                      rgba="0.9 0.8 0.3 0.4")
    return ET.tostring(root, encoding="unicode")
