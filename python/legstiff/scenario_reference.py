"""The scenario reference page's tables, written from the schema that legstiff.scenario validates with
(scenario_schema), so that the reference cannot drift from it (docs/gen_scenario_reference.py writes the page)."""
from __future__ import annotations

from dataclasses import fields
from typing import Any, Dict, Optional

from . import scenario_schema
from .scenario import _COPIED, Scenario


def reference_markdown(other_defaults: Optional[Dict[str, Dict[str, Any]]] = None) -> str:
    """Every section and key a scenario file may have, as Markdown tables: what each must be, whether it is
    required, and its default. Written from the schema itself (docs/gen_scenario_reference.py), so that the
    reference cannot drift from it. other_defaults gives defaults kept elsewhere ([mujoco]: legstiff.mujoco_run)."""
    defaults: Dict[str, Dict[str, Any]] = {s: dict(d) for s, d in (other_defaults or {}).items()}
    attrs = {f.name: f for f in fields(Scenario)}
    for section, key, attr in _COPIED:
        defaults.setdefault(section, {})[key] = attrs[attr].default
    out, current = [], None
    for section, key, expected, required in scenario_schema.keys():
        if section != current:
            if current is not None:
                out.append("")
            out += [f"## `[{section}]`", "", "| key | must be | default |", "|---|---|---|"]
            current = section
        if required:
            default = "required"
        elif key in defaults.get(section, {}):
            default = f"`{defaults[section][key]!r}`"
        else:
            default = "optional"
        out.append(f"| `{key}` | {expected} | {default} |")
    out.append("")
    return "\n".join(out)
