"""The scenario file's schema: every section and key, its type, its bounds and what it means, written once as
pydantic models. `legstiff.scenario` validates a parsed TOML document against it; the scenario reference page is
written from it (`scenario_reference.py`); `json_schema()` gives it to other tools. What needs the robot (a frame
exists, q0 has nq entries) is checked after, in `legstiff.scenario`.

TOML types are kept strictly: a string is never read as a number, nor true as 1.
"""
from __future__ import annotations

import math
from typing import Annotated, Any, Dict, Iterator, List, Literal, Optional, Tuple, Union

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, StrictBool, StrictFloat, StrictInt, StrictStr
from pydantic import ValidationError  # noqa: F401 (re-exported for legstiff.scenario)


def _finite(x):
    if not math.isfinite(x):
        raise ValueError("not finite")
    return x


def _bound(lo=None, hi=None, strict=False):
    def check(x):
        if lo is not None and (x <= lo if strict else x < lo):
            raise ValueError("out of range")
        if hi is not None and x > hi:
            raise ValueError("out of range")
        return x
    return AfterValidator(check)


Number = Annotated[Union[StrictInt, StrictFloat], AfterValidator(_finite)]
NonNegative = Annotated[Number, _bound(0.0)]
Positive = Annotated[Number, _bound(0.0, strict=True)]
Vector = List[Number]
Triple = Annotated[List[Number], Field(min_length=3, max_length=3)]
Count = Annotated[StrictInt, _bound(0, strict=True)]


def key(description: str, default: Any = None):
    """A key of a section: what it must be, in the words of the error messages and the reference page."""
    return Field(default=default, description=description)


def required(description: str):
    return Field(description=description)


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


class ArmSpec(_Section):
    urdf: StrictStr = required("a string: the arm's URDF")
    urdf_package: Optional[StrictStr] = key("a PyPI distribution name")
    parent: StrictStr = required("a string: the link the arm is mounted on")
    xyz: Optional[Triple] = key("three numbers (m)")
    rpy: Optional[Triple] = key("three numbers (rad)")
    prefix: Optional[StrictStr] = key("a string")


class Robot(_Section):
    urdf: Optional[StrictStr] = key("a string")
    urdf_package: Optional[StrictStr] = key("a PyPI distribution name")
    builtin: Optional[Literal["paper_quadruped"]] = key("'paper_quadruped'")
    arm: Optional[ArmSpec] = key("a table: urdf, parent, optional urdf_package, xyz, rpy, prefix")
    floating_base: Optional[Literal["spatial", "planar", "fixed"]] = key("'spatial', 'planar' or 'fixed'")
    feet: Annotated[List[StrictStr], Field(min_length=1)] = required("a list of strings")
    end_effector: StrictStr = required("a string")
    q0: Union[Vector, Dict[StrictStr, Union[Number, Vector]]] = required(
        "a list of numbers (q in the model's order), or a table of joint name = position (a number; the floating "
        "base's, a list; a continuous joint's, its angle or (cos, sin))")
    unbounded_zero_effort: Optional[StrictBool] = key(
        "true or false: read a URDF effort=\"0\" as unbounded (noted), else an error")
    torque_limits: Optional[Dict[StrictStr, NonNegative]] = key("a table of joint name = limit (N m)")


class Ground(_Section):
    normal: Optional[Vector] = key("a list of numbers")
    normals: Optional[Dict[StrictStr, Vector]] = key("a table of foot frame = normal")


class Plane(_Section):
    normal: Vector = required("a list of numbers")
    stiffness: NonNegative = required("a number >= 0 (N/m)")


class Task(_Section):
    slide: Vector = required("a list of numbers")
    press_force: Optional[Positive] = key("a number > 0 (N)")
    press_depth: Optional[Positive] = key("a number > 0 (m)")
    orientation_rpy: Optional[Triple] = key("three numbers (rad)")
    orientation_frame: Optional[StrictStr] = key("a string")


class Limits(_Section):
    min_normal_force: Optional[NonNegative] = key("a number >= 0 (N)")
    friction_ratio: Optional[Positive] = key("a number > 0")
    friction_facets: Optional[Annotated[StrictInt, _bound(3)]] = key("an integer >= 3")
    stability_margin: Optional[NonNegative] = key("a number >= 0 (m)")


class Control(_Section):
    kp: Optional[NonNegative] = key("a number >= 0 (1/s^2)")
    kd: Optional[NonNegative] = key("a number >= 0 (1/s)")
    rate: Optional[Positive] = key("a number > 0 (Hz)")
    trajectory: Optional[Literal["task_space", "quartic", "quintic"]] = key("'task_space', 'quartic' or 'quintic'")
    duration: Optional[Union[Positive, Literal["auto"]]] = key("a number > 0 (s), or 'auto'")
    ee_position_gain: Optional[NonNegative] = key("a number >= 0 (1/s)")
    ee_force_gain: Optional[NonNegative] = key("a number >= 0 (1/s)")
    estimate_environment: Optional[StrictBool] = key("true or false")


class Mujoco(_Section):
    rate: Optional[Positive] = key("a number > 0 (Hz)")
    timestep: Optional[Positive] = key("a number > 0 (s)")
    foot_contact: Optional[Literal["stiff", "default"]] = key("'stiff' or 'default'")
    settle: Optional[NonNegative] = key("a number >= 0 (s)")
    extra_duration: Optional[NonNegative] = key("a number >= 0 (s)")
    stiffness_scale: Optional[Positive] = key("a number > 0")
    normal_tilt_deg: Optional[Annotated[Number, _bound(0.0, 45.0)]] = key("a number in [0, 45] (degrees)")


class Simulation(_Section):
    duration: Optional[Positive] = key("a number > 0 (s)")
    step: Optional[Positive] = key("a number > 0 (s)")
    friction: Optional[NonNegative] = key("a number >= 0 (mu for the slip flags)")


class Claims(_Section):
    baseline_leaves_friction_band: Optional[StrictBool] = key("true or false")


class Planner(_Section):
    backend: Optional[Literal["ipopt", "nlopt"]] = key("'ipopt' or 'nlopt'")
    posture_weight: Optional[Union[NonNegative, Literal["auto"]]] = key("a number >= 0, or 'auto'")
    multistart: Optional[StrictBool] = key("true or false")
    joint_travel: Optional[Union[Positive, Literal["none"]]] = key("a number > 0 (rad or m), or 'none'")
    max_iterations: Optional[Count] = key("an integer > 0")


class ScenarioFile(_Section):
    """A scenario file: [robot], [plane] and [task] are required, the other sections optional."""
    robot: Robot = required("the robot, its stance and its start")
    ground: Optional[Ground] = key("the ground's normals")
    plane: Plane = required("the compliant plane")
    task: Task = required("what the end-effector does")
    limits: Optional[Limits] = key("the QP's contact rows")
    control: Optional[Control] = key("the controller and the trajectory")
    mujoco: Optional[Mujoco] = key("the MuJoCo run")
    simulation: Optional[Simulation] = key("the simulated run")
    claims: Optional[Claims] = key("what the report claims")
    planner: Optional[Planner] = key("the final-configuration planner (27)")


def _inner(annotation) -> type:
    return next(a for a in annotation.__args__ if isinstance(a, type) and issubclass(a, BaseModel))


# Read once from the file's model: the messages, keys() and the reference page all look sections up here.
_SECTIONS: Dict[str, type] = {name: f.annotation if isinstance(f.annotation, type) else _inner(f.annotation)
                              for name, f in ScenarioFile.model_fields.items()}


def sections() -> Dict[str, type]:
    """section name -> its model, in the file's order (a copy: the schema itself is fixed)."""
    return dict(_SECTIONS)


def keys() -> Iterator[Tuple[str, str, str, bool]]:
    """(section, key, what it must be, required) for every key, in the file's order."""
    for section, model in _SECTIONS.items():
        for name, f in model.model_fields.items():
            yield section, name, f.description, f.is_required()


def json_schema() -> Dict[str, Any]:
    """The schema as JSON Schema (draft 2020-12), for editors and other tools."""
    return ScenarioFile.model_json_schema()


def first_problem(doc: dict) -> Optional[str]:
    """The first thing wrong with a parsed TOML document, as 'section.key must be ...', or None when it fits."""
    if not isinstance(doc, dict):
        return "a scenario must be a TOML table"
    for section, body in doc.items():  # section-level problems first, named as the file names them
        if section not in ScenarioFile.model_fields:
            return f"unknown section [{section}]; expected one of {sorted(ScenarioFile.model_fields)}"
        if not isinstance(body, dict):
            return f"[{section}] must be a table"
    try:
        ScenarioFile.model_validate(doc)
    except ValidationError as e:
        return _message(e.errors()[0], doc)
    return None


def _message(err: dict, doc: dict) -> str:
    loc = [p for p in err["loc"] if isinstance(p, str)]
    section = loc[0]
    if len(loc) == 1:  # a required section left out: named by its first required key, as an empty one would be
        first = next(k for k, f in _SECTIONS[section].model_fields.items() if f.is_required())
        return f"missing {section}.{first}"
    name = loc[1]
    model = _SECTIONS[section]
    if err["type"] == "extra_forbidden" and len(loc) == 2:
        return f"unknown key {section}.{name}; expected one of {sorted(model.model_fields)}"
    if err["type"] == "missing" and len(loc) == 2:
        return f"missing {section}.{name}"
    value = doc.get(section, {}).get(name)
    return f"{section}.{name} must be {model.model_fields[name].description}, got {value!r}"
