"""Scenario files: one TOML file describes a robot, its stance, the compliant plane, the task and the settings.

Every field is checked before anything runs; an error names the field (``section.key``) and what was expected.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, distribution
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

from . import _core, robots, scenario_schema
from .geometry import rpy_matrix


class ScenarioError(ValueError):
    """A scenario file that cannot be run; the message names the field."""


# The optional keys copied as given onto a Scenario attribute, whose default is then the key's: (section, key, attr).
_COPIED = [("limits", "min_normal_force", "min_normal_force"), ("limits", "friction_ratio", "friction_ratio"),
           ("limits", "friction_facets", "friction_facets"), ("limits", "stability_margin", "stability_margin"),
           ("control", "kp", "kp"), ("control", "kd", "kd"), ("control", "rate", "rate"),
           ("control", "trajectory", "trajectory"), ("control", "duration", "trajectory_duration"),
           ("control", "ee_position_gain", "ee_position_gain"), ("control", "ee_force_gain", "ee_force_gain"),
           ("control", "estimate_environment", "estimate_environment"),
           ("simulation", "duration", "sim_duration"), ("simulation", "step", "sim_step"),
           ("simulation", "friction", "friction_mu"), ("planner", "backend", "backend"),
           ("planner", "posture_weight", "posture_weight"), ("planner", "max_iterations", "max_iterations"),
           ("planner", "multistart", "multistart"), ("planner", "joint_travel", "joint_travel"),
           ("claims", "baseline_leaves_friction_band", "expect_baseline_slip")]


@dataclass
class Scenario:
    """A validated scenario. Build with :func:`load` or :func:`paper`."""

    name: str
    model: Any
    q0: np.ndarray
    feet: List[str]
    end_effector: str
    ground_normals: Dict[str, np.ndarray]
    plane_normal: np.ndarray
    stiffness: float
    slide: np.ndarray
    depth: float
    orientation: Optional[np.ndarray] = None
    orientation_frame: str = ""
    torque_limit: np.ndarray = field(default_factory=lambda: np.zeros(0))
    min_normal_force: float = 10.0
    friction_ratio: float = 0.2
    friction_facets: int = 4
    stability_margin: float = 0.0
    kp: float = 300.0
    kd: float = 120.0
    rate: float = 200.0
    trajectory: str = "task_space"  # on the stance manifold; 'quartic' (the paper's) and 'quintic' are joint space
    trajectory_duration: Any = 0.6  # s, or "auto": the shortest that keeps (26) feasible with margins
    sim_duration: float = 2.0
    sim_step: float = 1e-3
    friction_mu: float = 0.5
    backend: str = "ipopt"
    posture_weight: Any = "auto"  # or a number; auto scales it by the torque cost of holding q0
    multistart: bool = True       # both backends from q0 and a perturbed start; the best with a feasible path
    joint_travel: Any = 1.5       # q_f within this of q0 on each revolute, prismatic joint (rad or m); "none": URDF limits
    max_iterations: int = 500
    expect_baseline_slip: bool = False
    ee_position_gain: float = 5.0  # 1/s: integral end-effector re-targeting at rest (0: the paper's controller)
    ee_force_gain: float = 5.0     # 1/s: integral loop on a measured plane force (where an engine measures one)
    estimate_environment: bool = False  # estimate k and n online from the measured force
    mujoco: Dict[str, Any] = field(default_factory=dict)  # the [mujoco] table; see legstiff.mujoco_run
    urdf_files: List[Tuple[str, str]] = field(default_factory=list)  # (resolved path, link prefix) of each URDF

    @property
    def press_force(self) -> float:
        return self.stiffness * self.depth

    def build(self):
        """The stance, the plane through r_D(q0), r_D(q0) and the target r_Df = r_D(q0) + slide - depth n."""
        m = self.model
        feet = [_core.Foot(f, m.frame_position(self.q0, f), self.ground_normals.get(f, np.zeros(0)), self.friction_mu)
                for f in self.feet]
        stance = _core.Stance(m, feet)
        r0 = m.frame_position(self.q0, self.end_effector)
        plane = _core.CompliantPlane(m, self.end_effector, r0, self.plane_normal, self.stiffness)
        target = r0 + self.slide - self.depth * plane.normal
        return stance, plane, r0, target


def _vec3(x):
    x = np.asarray(x, dtype=float)
    return np.r_[x, 0.0] if x.size == 2 else x


def _check_schema(doc: dict, source: str):
    problem = scenario_schema.first_problem(doc)  # every key's type and bounds, from the one schema
    if problem:
        raise ScenarioError(f"{source}: {problem}")


def _resolve_urdf(robot: dict, base_dir: str, source: str, what: str = "robot.urdf") -> str:
    path = robot["urdf"]
    if "urdf_package" in robot:
        try:
            dist = distribution(robot["urdf_package"])
        except PackageNotFoundError:
            raise ScenarioError(f"{source}: robot.urdf_package '{robot['urdf_package']}' is not installed") from None
        candidates = [dist.locate_file(os.path.join("cmeel.prefix", "share", robot["urdf_package"], path)),
                      dist.locate_file(path)]
        for c in candidates:
            if os.path.exists(str(c)):
                return str(c)
        raise ScenarioError(f"{source}: {what} '{path}' not found in package '{robot['urdf_package']}'")
    full = path if os.path.isabs(path) else os.path.join(base_dir, path)
    if not os.path.exists(full):
        raise ScenarioError(f"{source}: {what} '{path}' not found (paths are relative to the scenario file)")
    return full


def _load_robot(robot: dict, base_dir: str, source: str):
    """The robot's model and its URDF files as (path, link prefix); with [robot.arm], the arm's URDF mounted on the
    base's by a fixed joint first."""
    path = _resolve_urdf(robot, base_dir, source)
    base = robot.get("floating_base", "spatial")
    zero = robot.get("unbounded_zero_effort", False)
    if "arm" not in robot:
        return _core.Model.from_urdf(path, base, unbounded_zero_effort=zero), [(path, "")]
    arm = dict(robot["arm"])
    arm.setdefault("urdf_package", robot.get("urdf_package"))
    if arm["urdf_package"] is None:
        del arm["urdf_package"]
    arm_path = _resolve_urdf(arm, base_dir, source, "robot.arm.urdf")
    with open(path) as fb, open(arm_path) as fa:
        try:
            xml = robots.attach(fb.read(), fa.read(), arm["parent"], arm.get("xyz", (0, 0, 0)),
                                arm.get("rpy", (0, 0, 0)), arm.get("prefix", ""))
        except robots.AssemblyError as e:
            raise ScenarioError(f"{source}: robot.arm: {e}") from None
    return (_core.Model.from_urdf_string(xml, base, unbounded_zero_effort=zero),
            [(path, ""), (arm_path, arm.get("prefix", ""))])


# The coordinates of the joints that take more than one, as the messages spell them.
_ARITY = {_core.JointType.Continuous: " (cos, sin)", _core.JointType.FreeFlyer: " (x y z, quaternion x y z w)",
          _core.JointType.Planar: " (x y theta)"}


def _coordinate_order(model) -> str:
    """The joints in the order of their coordinates in q, with the arity of those that take more than one."""
    return ", ".join(b.joint_name + _ARITY.get(b.joint_type, "") for b in model.bodies if b.nq)


def _q_from_table(model, table: dict, source: str) -> np.ndarray:
    """q in the model's order from robot.q0 given by joint name: every joint with coordinates named once, a number
    for a revolute or prismatic joint, the floating base's coordinates as a list, a continuous joint's angle (rad)
    or its (cos, sin)."""
    joints = [b for b in model.bodies if b.nq]
    names = [b.joint_name for b in joints]
    unknown = [j for j in table if j not in names]
    if unknown:
        raise ScenarioError(f"{source}: robot.q0 names {', '.join(repr(j) for j in unknown)}, not a joint with "
                            f"coordinates; they are {_coordinate_order(model)}")
    missing = [j for j in names if j not in table]
    if missing:
        raise ScenarioError(f"{source}: robot.q0 leaves out {', '.join(missing)}; a table names every joint with "
                            f"coordinates: {_coordinate_order(model)}")
    q = np.zeros(model.nq)
    for b in joints:
        value = np.atleast_1d(np.asarray(table[b.joint_name], dtype=float))
        if b.joint_type == _core.JointType.Continuous and value.size == 1:
            value = np.array([np.cos(value[0]), np.sin(value[0])])  # the angle, as its (cos, sin)
        if value.size != b.nq:
            want = "1" if b.nq == 1 else f"{b.nq}{_ARITY[b.joint_type]}" + (", or an angle" if b.nq == 2 else "")
            raise ScenarioError(f"{source}: robot.q0.{b.joint_name} has {value.size} entries, expected {want}")
        q[b.idx_q:b.idx_q + b.nq] = value
    return q


def _check_position_limits(model, q0: np.ndarray, source: str, by_name: bool):
    """q0 inside every revolute and prismatic joint's URDF limits. The planner keeps q_f inside them, and a q0
    outside is mostly a q0 written in another joint order (an arm mounted mid-tree puts its joints between the
    legs'), which the planner would otherwise report only as an empty joint box."""
    lo, hi = np.asarray(model.lower_position_limit), np.asarray(model.upper_position_limit)
    for b in model.bodies:
        if b.joint_type not in (_core.JointType.Revolute, _core.JointType.Prismatic):
            continue
        i = b.idx_q
        if lo[i] <= q0[i] <= hi[i]:
            continue
        if by_name:
            raise ScenarioError(f"{source}: robot.q0.{b.joint_name} = {q0[i]:g} is outside its limits "
                                f"[{lo[i]:g}, {hi[i]:g}]")
        raise ScenarioError(f"{source}: robot.q0[{i}] = {q0[i]:g} is outside the limits [{lo[i]:g}, {hi[i]:g}] "
                            f"of joint '{b.joint_name}'; q0 lists the coordinates in the model's order: "
                            f"{_coordinate_order(model)}")


def from_dict(doc: dict, base_dir: str = ".", source: str = "<scenario>", name: str = "scenario") -> Scenario:
    """Validate a parsed scenario document and build its model."""
    _check_schema(doc, source)
    robot = doc["robot"]
    if ("urdf" in robot) == ("builtin" in robot):
        raise ScenarioError(f"{source}: give exactly one of robot.urdf or robot.builtin")
    urdf_files: List[Tuple[str, str]] = []
    if "builtin" in robot:
        model = _core.paper_quadruped()
        if robot.get("floating_base", "planar") != "planar":
            raise ScenarioError(f"{source}: robot.floating_base must be 'planar' for the builtin paper_quadruped")
    else:
        try:
            model, urdf_files = _load_robot(robot, base_dir, source)
        except ScenarioError:  # already names its field (robot.arm, robot.urdf): not wrapped a second time
            raise
        except ValueError as e:
            hint = "; in a scenario: robot.unbounded_zero_effort = true" if "unbounded_zero_effort" in str(e) else ""
            raise ScenarioError(f"{source}: robot.urdf: {e}{hint}") from None
    for f in robot["feet"] + [robot["end_effector"]]:
        if not model.has_frame(f):
            raise ScenarioError(f"{source}: frame '{f}' (robot.feet / robot.end_effector) is not in the model; "
                                f"frames are {model.frame_names()}")
    by_name = isinstance(robot["q0"], dict)
    q0 = _q_from_table(model, robot["q0"], source) if by_name else np.asarray(robot["q0"], dtype=float)
    if q0.size != model.nq:
        raise ScenarioError(f"{source}: robot.q0 has {q0.size} entries, expected nq = {model.nq} "
                            f"({_coordinate_order(model)})")
    try:  # the unit quaternion and (cos, sin) pairs: the C++ rule, not a second copy of it
        model.check_configuration(q0, "robot.q0")
    except ValueError as e:
        raise ScenarioError(f"{source}: {e}") from None
    _check_position_limits(model, q0, source, by_name)
    planar = model.floating_base == _core.FloatingBase.Planar
    dim = 2 if planar else 3

    def vector(section, key, value):
        v = np.asarray(value, dtype=float)
        if v.size != dim:
            raise ScenarioError(f"{source}: {section}.{key} must have {dim} entries for this model, got {v.size}")
        if np.linalg.norm(v) == 0 and key != "slide":
            raise ScenarioError(f"{source}: {section}.{key} must be non-zero")
        return _vec3(v)

    tl = model.effort_limit[model.nv - model.na:].copy()
    names = model.actuated_joint_names()
    for j, lim in robot.get("torque_limits", {}).items():
        if j not in names:
            raise ScenarioError(f"{source}: robot.torque_limits names unknown joint '{j}'; joints are {names}")
        tl[names.index(j)] = lim
    ground = doc.get("ground", {})
    normals = {}
    if "normal" in ground:
        for f in robot["feet"]:
            normals[f] = vector("ground", "normal", ground["normal"])
    for f, n in ground.get("normals", {}).items():
        if f not in robot["feet"]:
            raise ScenarioError(f"{source}: ground.normals names '{f}', which is not in robot.feet")
        normals[f] = vector("ground", f"normals.{f}", n)
    plane, task = doc["plane"], doc["task"]
    pn = vector("plane", "normal", plane["normal"])
    pn = pn / np.linalg.norm(pn)
    slide = vector("task", "slide", task["slide"])
    if abs(slide @ pn) > 1e-9 * max(np.linalg.norm(slide), 1.0):
        raise ScenarioError(f"{source}: task.slide must lie in the plane (perpendicular to plane.normal); "
                            f"its normal component is {slide @ pn:.3g} m")
    if ("press_force" in task) == ("press_depth" in task):
        raise ScenarioError(f"{source}: give exactly one of task.press_force or task.press_depth")
    k = float(plane["stiffness"])
    if "press_force" in task:
        if k <= 0:
            raise ScenarioError(f"{source}: task.press_force needs plane.stiffness > 0")
        depth = task["press_force"] / k
    else:
        depth = float(task["press_depth"])
    orientation, oframe = None, task.get("orientation_frame", "")
    if "orientation_rpy" in task:
        if not oframe:
            raise ScenarioError(f"{source}: task.orientation_rpy needs task.orientation_frame")
        if not model.has_frame(oframe):
            raise ScenarioError(f"{source}: task.orientation_frame '{oframe}' is not in the model")
        orientation = rpy_matrix(*task["orientation_rpy"])
    sc = Scenario(name=name, model=model, q0=q0, feet=list(robot["feet"]), end_effector=robot["end_effector"],
                  ground_normals=normals, plane_normal=pn, stiffness=k, slide=slide, depth=depth,
                  orientation=orientation, orientation_frame=oframe, torque_limit=tl, urdf_files=urdf_files)
    for section, key, attr in _COPIED:
        if key in doc.get(section, {}):
            setattr(sc, attr, doc[section][key])
    sc.mujoco = dict(doc.get("mujoco", {}))
    if sc.sim_step > 1.0 / sc.rate:
        raise ScenarioError(f"{source}: simulation.step {sc.sim_step} s is larger than the control period "
                            f"{1.0 / sc.rate} s")
    return sc


def loads_toml(text: str, source: str) -> dict:
    """The parsed TOML document in text; ScenarioError, naming source, when it is not TOML or nests too deeply for
    the parser (tomllib recurses once per level: fuzzing found a file of inline tables nested thousands deep)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(f"{source}: not valid TOML: {e}") from None
    except RecursionError:
        raise ScenarioError(f"{source}: not read: tables or arrays nested too deeply") from None


def read_toml(path: str, what: str = "scenario") -> dict:
    """The parsed TOML document at path; ScenarioError when it is missing, not UTF-8, or not TOML."""
    if not os.path.exists(path):
        raise ScenarioError(f"{what} file not found: '{path}'")
    with open(path, "rb") as fh:
        data = fh.read()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(f"{path}: not valid TOML: not UTF-8 ({e})") from None
    return loads_toml(text, path)


def load(path: str) -> Scenario:
    """Read and validate a scenario TOML file; paths inside are relative to the file."""
    doc = read_toml(path)
    name = os.path.splitext(os.path.basename(path))[0]
    return from_dict(doc, os.path.dirname(os.path.abspath(path)), path, name)


def paper() -> Scenario:
    """The paper's planar example exactly as docs/paper_example.md specifies it (the scenario `reproduce` runs)."""
    return load(os.path.join(os.path.dirname(__file__), "scenarios", "paper.toml"))

