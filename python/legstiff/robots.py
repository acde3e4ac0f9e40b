"""Legged manipulators assembled from separate URDFs: an arm mounted on a legged base by a fixed joint."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import Sequence


class AssemblyError(ValueError):
    """A URDF cannot be assembled: names the file part and the problem."""


def _root_link(robot: ET.Element, what: str) -> str:
    links = [l.get("name") for l in robot.findall("link")]
    children = {j.find("child").get("link") for j in robot.findall("joint") if j.find("child") is not None}
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise AssemblyError(f"{what}: expected one root link, found {roots}")
    return roots[0]


def attach(base_xml: str, arm_xml: str, parent: str, xyz: Sequence[float] = (0.0, 0.0, 0.0),
           rpy: Sequence[float] = (0.0, 0.0, 0.0), prefix: str = "", name: str = "") -> str:
    """The base URDF with the arm's links and joints added below `parent` through a fixed joint at (xyz, rpy).

    `prefix` is put before every arm link and joint name (needed when names clash, which is an error otherwise).
    Only <link> and <joint> elements of the arm are kept: its transmissions, plugins and materials are not."""
    try:
        base, arm = ET.fromstring(base_xml), ET.fromstring(arm_xml)
    except ET.ParseError as e:
        raise AssemblyError(f"not valid URDF XML: {e}") from None
    if parent not in {l.get("name") for l in base.findall("link")}:
        raise AssemblyError(f"parent link '{parent}' is not in the base URDF")
    rename = lambda n: prefix + n  # noqa: E731
    arm_root = _root_link(arm, "arm URDF")
    taken = {e.get("name") for e in base.findall("link")} | {e.get("name") for e in base.findall("joint")}
    for e in arm.findall("link") + arm.findall("joint"):
        new = rename(e.get("name"))
        if new in taken:
            raise AssemblyError(f"arm {e.tag} '{new}' is also in the base URDF; give a prefix")
        e.set("name", new)
        for tag in ("parent", "child"):
            ref = e.find(tag)
            if ref is not None:
                ref.set("link", rename(ref.get("link")))
        base.append(e)
    mount = ET.SubElement(base, "joint", {"name": rename("mount"), "type": "fixed"})
    ET.SubElement(mount, "parent", {"link": parent})
    ET.SubElement(mount, "child", {"link": rename(arm_root)})
    ET.SubElement(mount, "origin", {"xyz": " ".join(f"{float(v):.17g}" for v in xyz),
                                    "rpy": " ".join(f"{float(v):.17g}" for v in rpy)})
    if name:
        base.set("name", name)
    return ET.tostring(base, encoding="unicode")
