"""The scenario schema (legstiff.scenario_schema): one pydantic model per section, the only place the keys' types and
bounds are written. Every key must reject a wrong value naming itself, the loader must use it, and the reference
page and the JSON Schema must be written from it."""
import copy
import glob
import os

import pytest

import legstiff
from legstiff import scenario, scenario_reference, scenario_schema

try:
    import tomllib
except ModuleNotFoundError:
    import tomli as tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
PACKAGED = os.path.join(os.path.dirname(legstiff.__file__), "scenarios")


def _files():
    return sorted(glob.glob(os.path.join(PACKAGED, "*.toml")) + glob.glob(os.path.join(ROOT, "examples", "*.toml")))


def _paper():
    with open(os.path.join(PACKAGED, "paper.toml"), "rb") as fh:
        return tomllib.load(fh)


def test_every_shipped_scenario_fits_the_schema():
    files = _files()
    assert len(files) >= 5, files
    for path in files:
        with open(path, "rb") as fh:
            assert scenario_schema.first_problem(tomllib.load(fh)) is None, path


def _wrong_value(section, key):
    """A value of the wrong TOML type for the key: a string, or a number for a key that takes any string."""
    doc = _paper()
    doc.setdefault(section, {})[key] = "twelve"
    return "twelve" if scenario_schema.first_problem(doc) else 12.5


def test_every_key_rejects_a_wrong_value_naming_itself():
    checked = 0
    for section, key, expected, _ in scenario_schema.keys():
        doc = _paper()
        doc.setdefault(section, {})[key] = _wrong_value(section, key)
        message = scenario_schema.first_problem(doc)
        assert message == f"{section}.{key} must be {expected}, got {doc[section][key]!r}", (section, key, message)
        checked += 1
    assert checked == sum(len(m.model_fields) for m in scenario_schema.sections().values()) >= 47


@pytest.mark.parametrize("section,key,value", [
    ("plane", "stiffness", -1.0), ("control", "rate", 0.0), ("control", "rate", True), ("control", "kp", float("inf")),
    ("limits", "friction_facets", 2), ("limits", "friction_facets", 4.0), ("mujoco", "normal_tilt_deg", 46.0),
    ("task", "orientation_rpy", [0.0, 0.0]), ("robot", "feet", []), ("robot", "torque_limits", {"hip": -1.0}),
    ("planner", "joint_travel", "some"), ("planner", "max_iterations", 0), ("robot", "q0", [0.0, "1"]),
])
def test_bounds_and_strict_types_are_enforced(section, key, value):
    doc = _paper()
    doc.setdefault(section, {})[key] = value
    assert scenario_schema.first_problem(doc).startswith(f"{section}.{key} must be ")


def test_unknown_and_missing_names_are_given():
    doc = _paper()
    doc["plane"]["colour"] = 1
    assert scenario_schema.first_problem(doc) == "unknown key plane.colour; expected one of ['normal', 'stiffness']"
    doc = _paper()
    doc["limitz"] = {}
    assert scenario_schema.first_problem(doc).startswith("unknown section [limitz]; expected one of ['claims'")
    doc = _paper()
    del doc["task"]
    assert scenario_schema.first_problem(doc) == "missing task.slide"
    doc = _paper()
    del doc["robot"]["q0"]
    assert scenario_schema.first_problem(doc) == "missing robot.q0"
    doc = _paper()
    doc["limits"] = 3
    assert scenario_schema.first_problem(doc) == "[limits] must be a table"


def test_the_loader_reports_the_schemas_message(tmp_path):
    doc = _paper()
    path = tmp_path / "bad.toml"
    with open(os.path.join(PACKAGED, "paper.toml")) as fh:
        text = fh.read()
    assert "stiffness = " in text
    bad = copy.deepcopy(doc)
    bad["plane"]["stiffness"] = "stiff"
    path.write_text(text.replace(f"stiffness = {doc['plane']['stiffness']!r}", 'stiffness = "stiff"', 1))
    with pytest.raises(scenario.ScenarioError) as e:
        scenario.load(str(path))
    assert str(e.value).endswith(scenario_schema.first_problem(bad)), str(e.value)


def test_reference_page_and_json_schema_are_written_from_the_schema():
    page = scenario_reference.reference_markdown()
    keys = list(scenario_schema.keys())
    for section, key, expected, required in keys:
        assert f"## `[{section}]`" in page
        assert f"| `{key}` | {expected} |" in page, (section, key)
    assert page.count("| required |") == sum(r for *_, r in keys) >= 6
    schema = scenario_schema.json_schema()
    assert set(schema["properties"]) == set(scenario_schema.sections())
    assert set(schema["required"]) == {"robot", "plane", "task"}
    defs = schema["$defs"]
    for section, model in scenario_schema.sections().items():
        d = defs[model.__name__]
        assert d["additionalProperties"] is False, section
        assert set(d.get("required", [])) == {k for s, k, _, r in keys if s == section and r}, section
