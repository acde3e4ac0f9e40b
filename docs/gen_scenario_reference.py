"""Writes scenario_reference.md from the scenario schema itself (legstiff.scenario_schema), with
the [mujoco] defaults of legstiff.mujoco_run, so that the page cannot drift from what `legstiff run` accepts."""
import dataclasses
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def main() -> None:
    from legstiff import scenario_reference

    other = {}
    try:
        from legstiff import mujoco_run
        other["mujoco"] = {f.name: f.default for f in dataclasses.fields(mujoco_run.EngineSettings)}
    except ImportError:  # MuJoCo not installed: its table is listed without defaults
        pass
    text = "\n".join([
        "# Scenario files", "",
        "A scenario is one TOML file (see `examples/b1_z1_wall.toml` and the tutorial). Every key below is checked "
        "before anything runs, and an error names it (`section.key`). Generated from `legstiff/scenario.py` by "
        "`docs/gen_scenario_reference.py`.", "",
        "Beyond each key's own check: exactly one of `robot.urdf` and `robot.builtin`; exactly one of "
        "`task.press_force` and `task.press_depth`; `robot.q0`, as a list, has nq entries in the model's joint "
        "order (a unit quaternion for a spatial base, a unit (cos, sin) for each continuous joint) and, as a table, "
        "names every joint with coordinates once; each revolute and prismatic joint is inside its URDF limits; vectors have the model's dimension; `task.slide` lies in the plane; "
        "`simulation.step` is at most "
        "the control period.", "",
        scenario_reference.reference_markdown(other)])
    with open(os.path.join(HERE, "scenario_reference.md"), "w") as fh:
        fh.write(text + "\n")


if __name__ == "__main__":
    main()
