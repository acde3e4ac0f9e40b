"""Study files: a base scenario and a grid or random sample over its fields, each cell a scenario of its own.

    [study]
    scenario = "../b1_z1_wall.toml"   # relative to the study file
    stage = "path_check"              # 'planner', 'path_check' or 'simulation'
    engine = "legstiff"               # for 'simulation': 'legstiff' or 'mujoco'

    [set]                             # optional: fields set in every cell
    "control.duration" = "auto"

    [grid]                            # or [random] with count = N, seed = S and the same specs
    "task.press_force" = {from = 5, to = 60, steps = 12}
    "plane.tilt_deg" = {from = -40, to = 40, steps = 9, axis = [0, 0, 1]}
    "limits.friction_ratio" = {values = [0.2, 0.3, 0.5]}

A field is any `section.key` of the scenario file (checked by the same schema), or one of:
- `plane.tilt_deg`: the wall's normal (and the slide with it) rotated about `axis` (default: perpendicular to the
  normal and the vertical; z for a planar model), in degrees;
- `task.slide_deg`: the slide direction rotated in the plane about the normal, in degrees;
- `robot.q0[i]`: one entry of q0 given as a list; `robot.q0.<joint>`, one joint's position in q0 given as a table;
- `robot.urdf`: the robot itself, as a list of `values`.

A cell is sent to a worker as data (the scenario document and the text of any URDF that is not from a package), so
nothing assumes a shared file system; it is deterministic, and the same wherever it runs.
"""
from __future__ import annotations

import copy
import itertools
import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

import numpy as np

from .geometry import rotate, tilt_axis
from .scenario import ScenarioError, _check_schema, read_toml

STAGES = ("planner", "path_check", "simulation")
ENGINES = ("legstiff", "mujoco")


@dataclass
class Axis:
    field: str
    values: List[Any]                   # the grid's values; [low, high] when uniform
    axis: Optional[List[float]] = None  # for plane.tilt_deg
    uniform: bool = False               # [random]: drawn uniformly in [low, high], else among values


@dataclass
class Study:
    name: str
    source: str
    base: Dict[str, Any]          # the base scenario document
    base_dir: str                 # where its relative paths point
    files: Dict[str, str]         # URDF texts by path as written in the document (not from a package)
    stage: str
    engine: str
    axes: List[Axis]
    cells: List[Dict[str, Any]] = field(default_factory=list)  # {field: value} per cell, in index order
    base_path: str = ""           # the base scenario file

    def base_values(self) -> Dict[str, Any]:
        """The base scenario's value of each swept field (None where it has none)."""
        out = {}
        for a in self.axes:
            out[a.field] = 0.0 if a.field in ("plane.tilt_deg", "task.slide_deg") else _get(self.base, a.field)
        return out


def _get(doc, path):
    section, _, key = path.partition(".")
    q0 = doc.get(section, {}).get("q0")
    if key.startswith("q0[") and isinstance(q0, list):
        return q0[int(key[3:-1])]
    if key.startswith("q0.") and isinstance(q0, dict):
        return q0.get(key[3:])
    if section == "task" and key == "press_force" and "press_force" not in doc.get("task", {}):
        return None
    return doc.get(section, {}).get(key)


def _spec_values(name: str, spec, source: str) -> List[Any]:
    if isinstance(spec, dict) and "values" in spec:
        vals = spec["values"]
        if not isinstance(vals, list) or not vals:
            raise ScenarioError(f"{source}: grid.{name}.values must be a non-empty list")
        return list(vals)
    if isinstance(spec, dict) and {"from", "to", "steps"} <= set(spec):
        steps = spec["steps"]
        if not isinstance(steps, int) or steps < 1:
            raise ScenarioError(f"{source}: grid.{name}.steps must be an integer >= 1, got {steps!r}")
        return [float(x) for x in np.linspace(spec["from"], spec["to"], steps)]
    raise ScenarioError(f"{source}: grid.{name} must be {{from, to, steps}} or {{values = [...]}}, got {spec!r}")


def load(path: str) -> Study:
    doc = read_toml(path, "study")
    st = doc.get("study", {})
    if "scenario" not in st:
        raise ScenarioError(f"{path}: study.scenario (the base scenario file) is required")
    here = os.path.dirname(os.path.abspath(path))
    base_path = st["scenario"] if os.path.isabs(st["scenario"]) else os.path.join(here, st["scenario"])
    if not os.path.exists(base_path):
        raise ScenarioError(f"{path}: study.scenario '{st['scenario']}' not found")
    base = read_toml(base_path)
    # [set]: fields set in every cell, as in the base file (for example "control.duration" = "auto").
    for name, value in doc.get("set", {}).items():
        if "." not in name:
            raise ScenarioError(f"{path}: set.{name} is not a field 'section.key'")
        section, _, key = name.partition(".")
        base.setdefault(section, {})[key] = value
    _check_schema(base, f"{path} (base scenario with [set])")
    stage, engine = st.get("stage", "path_check"), st.get("engine", "legstiff")
    if stage not in STAGES:
        raise ScenarioError(f"{path}: study.stage must be one of {STAGES}, got {stage!r}")
    if engine not in ENGINES:
        raise ScenarioError(f"{path}: study.engine must be one of {ENGINES}, got {engine!r}")
    if ("grid" in doc) == ("random" in doc):
        raise ScenarioError(f"{path}: give exactly one of [grid] or [random]")
    table = dict(doc.get("grid") or doc.get("random"))
    count = seed = None
    if "random" in doc:
        count, seed = table.pop("count", None), table.pop("seed", 0)
        if not isinstance(count, int) or count < 1:
            raise ScenarioError(f"{path}: random.count must be an integer >= 1")
    axes = []
    for name, spec in table.items():
        if "." not in name:
            raise ScenarioError(f"{path}: '{name}' is not a field 'section.key'")
        ax = spec.get("axis") if isinstance(spec, dict) else None
        if name == "plane.tilt_deg" and ax is not None and (not isinstance(ax, list) or len(ax) != 3):
            raise ScenarioError(f"{path}: grid.plane.tilt_deg.axis must be three numbers")
        if count is not None and isinstance(spec, dict) and {"from", "to"} <= set(spec) and "values" not in spec:
            axes.append(Axis(name, [float(spec["from"]), float(spec["to"])], ax, uniform=True))
        else:
            axes.append(Axis(name, _spec_values(name, spec, path), ax))
    if not axes:
        raise ScenarioError(f"{path}: the study sweeps no field")
    base_dir = os.path.dirname(os.path.abspath(base_path))
    robot = base.get("robot", {})
    files = {}
    for owner in (robot, robot.get("arm", {}) if isinstance(robot.get("arm"), dict) else {}):
        if "urdf" in owner and "urdf_package" not in owner:
            p = owner["urdf"] if os.path.isabs(owner["urdf"]) else os.path.join(base_dir, owner["urdf"])
            if os.path.exists(p):
                with open(p) as fh:
                    files[owner["urdf"]] = fh.read()
    study = Study(os.path.splitext(os.path.basename(path))[0], path, base, base_dir, files, stage, engine, axes,
                  base_path=base_path)
    if count is None:
        study.cells = [dict(zip([a.field for a in axes], combo)) for combo in
                       itertools.product(*[a.values for a in axes])]
    else:
        rng = np.random.default_rng(seed)
        study.cells = [{a.field: float(rng.uniform(*a.values)) if a.uniform else a.values[int(rng.integers(
            len(a.values)))] for a in axes} for _ in range(count)]
    # Each value must give a valid scenario document: checked here by the schema, not later on a worker.
    by_name = {a.field: a for a in axes}
    for a in axes:
        for v in a.values:
            _check_schema(apply(study.base, {a.field: v}, by_name, path), f"{path} ({a.field} = {v!r})")
    return study


def _rotate(v, axis, degrees):
    return rotate(v, axis, math.radians(degrees))


def apply(base: Dict[str, Any], cell: Dict[str, Any], axes: Dict[str, Axis], source: str = "<study>") -> dict:
    """The scenario document of one cell: a deep copy of `base` with the cell's values set."""
    doc = copy.deepcopy(base)
    for name, value in cell.items():
        section, _, key = name.partition(".")
        if name == "plane.tilt_deg":
            n = np.asarray(doc["plane"]["normal"], float)
            planar = n.size == 2
            n3 = np.r_[n, 0.0] if planar else n
            ax = axes[name].axis if axes.get(name) and axes[name].axis else None
            if ax is None:
                ax = tilt_axis(n3, planar)
            rn = _rotate(n3, ax, value)
            doc["plane"]["normal"] = [float(x) for x in (rn[:2] if planar else rn)]
            s = np.asarray(doc["task"]["slide"], float)
            s3 = np.r_[s, 0.0] if planar else s
            rs = _rotate(s3, ax, value)
            rs -= rn * (rn @ rs) / (rn @ rn)  # stays in the plane
            doc["task"]["slide"] = [float(x) for x in (rs[:2] if planar else rs)]
        elif name == "task.slide_deg":
            n = np.asarray(doc["plane"]["normal"], float)
            n3 = np.r_[n, 0.0] if n.size == 2 else n
            s = np.asarray(doc["task"]["slide"], float)
            rs = _rotate(np.r_[s, 0.0] if s.size == 2 else s, n3, value)
            doc["task"]["slide"] = [float(x) for x in (rs[:s.size])]
        elif key.startswith(("q0[", "q0.")) and section == "robot" and \
                isinstance(doc["robot"]["q0"], dict) != key.startswith("q0."):
            form = "a table: sweep robot.q0.<joint>" if key.startswith("q0[") else "a list: sweep robot.q0[i]"
            raise ScenarioError(f"{source}: {name}: the base scenario gives robot.q0 as {form}")
        elif key.startswith("q0.") and section == "robot":
            doc["robot"]["q0"][key[3:]] = float(value)  # an unknown joint is the scenario's to name
        elif key.startswith("q0[") and key.endswith("]") and section == "robot":
            i = int(key[3:-1])
            if not 0 <= i < len(doc["robot"]["q0"]):
                raise ScenarioError(f"{source}: {name}: q0 has {len(doc['robot']['q0'])} entries")
            doc["robot"]["q0"][i] = float(value)
        else:
            if section == "task" and key in ("press_force", "press_depth"):
                doc["task"].pop("press_depth" if key == "press_force" else "press_force", None)
            doc.setdefault(section, {})[key] = value
    return doc
