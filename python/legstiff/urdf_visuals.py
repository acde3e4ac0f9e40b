"""The visual meshes of a robot's URDF files, resolved to files MuJoCo reads and placed on legstiff's bodies.

MuJoCo reads STL and OBJ meshes, not COLLADA. A COLLADA visual is drawn through an STL or OBJ of the same name
beside it or in the package's collision folder (the Z1 and UR arms of example-robot-data), else through the link's
collision meshes when MuJoCo reads them, else with the scene's sticks alone (B1's and ANYmal's meshes are COLLADA
only)."""
from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np

from .geometry import rpy_matrix

READABLE = (".stl", ".obj")


@dataclass(frozen=True)
class VisualMesh:
    body: int            # legstiff body index the mesh is fixed to
    file: str            # absolute path of an STL or OBJ file
    position: tuple      # mesh origin in the body frame (m)
    rotation: tuple      # its orientation in the body frame, a row-major 3x3 rotation
    scale: tuple         # per-axis scale of the mesh file


def resolve_mesh(filename: str, urdf_path: str) -> Optional[str]:
    """The file a URDF mesh reference names: package://PKG/REST found by walking up from the URDF (a folder named
    PKG, or one holding PKG), file:// and relative paths from the URDF's folder. None when nothing exists."""
    here = os.path.dirname(os.path.abspath(urdf_path))
    if filename.startswith("package://"):
        pkg, _, rest = filename[len("package://"):].partition("/")
        d = here
        while True:
            for cand in (os.path.join(d, rest) if os.path.basename(d) == pkg else None, os.path.join(d, pkg, rest)):
                if cand and os.path.exists(cand):
                    return cand
            parent = os.path.dirname(d)
            if parent == d:
                return None
            d = parent
    path = filename[len("file://"):] if filename.startswith("file://") else filename
    path = path if os.path.isabs(path) else os.path.join(here, path)
    return path if os.path.exists(path) else None


def readable(path: str) -> Optional[str]:
    """An STL or OBJ MuJoCo can load for this mesh file: itself, one of the same name beside it, or, in the ROS
    layout meshes/{visual,collision}, the same name in the collision folder."""
    stem, ext = os.path.splitext(path)
    if ext.lower() in READABLE:
        return path
    folder, name = os.path.split(stem)
    stems = [stem]
    if os.path.basename(folder) == "visual":
        stems.append(os.path.join(os.path.dirname(folder), "collision", name))
    for st in stems:
        for e in READABLE + tuple(x.upper() for x in READABLE):
            if os.path.exists(st + e):
                return st + e
    return None


def _vec(text: Optional[str], default: Sequence[float]) -> np.ndarray:
    return np.array([float(x) for x in text.split()]) if text else np.asarray(default, float)


def _usable(element, urdf_path: str) -> Optional[str]:
    ref = element.find("geometry/mesh").get("filename") or ""
    found = resolve_mesh(ref, urdf_path) if ref else None
    return readable(found) if found else None


def urdf_visuals(model, urdf_files: Sequence[Tuple[str, str]]) -> Tuple[List[VisualMesh], List[str]]:
    """Every <visual><mesh> of the URDF files ((path, link prefix) pairs, as Scenario.urdf_files) that MuJoCo can
    read, on the body its link was merged into; and the mesh references left out, with why."""
    frames = {f.name: f for f in model.frames}
    meshes, skipped = [], []
    for path, prefix in urdf_files:
        for link in ET.parse(path).getroot().iter("link"):
            frame = frames.get(prefix + link.get("name", ""))
            shapes = [e for e in link.findall("visual") if e.find("geometry/mesh") is not None]
            if not shapes:
                continue
            if frame is None:
                skipped.append(f"link '{link.get('name')}' (no such frame in the model)")
                continue
            found = [(e, _usable(e, path)) for e in shapes]
            if not all(u for _, u in found):  # COLLADA visuals: the collision meshes instead, if MuJoCo reads them
                collisions = [(e, _usable(e, path)) for e in link.findall("collision")
                              if e.find("geometry/mesh") is not None]
                if collisions and all(u for _, u in collisions):
                    found = collisions
            for element, usable in found:
                ref = element.find("geometry/mesh").get("filename")
                if usable is None:
                    skipped.append(f"{ref} (not found, or COLLADA only)")
                    continue
                origin = element.find("origin")
                xyz = _vec(origin.get("xyz") if origin is not None else None, (0, 0, 0))
                rpy = _vec(origin.get("rpy") if origin is not None else None, (0, 0, 0))
                R_f, p_f = np.asarray(frame.placement.R), np.asarray(frame.placement.p)
                R = R_f @ rpy_matrix(*rpy)
                meshes.append(VisualMesh(frame.body, usable, tuple(p_f + R_f @ xyz), tuple(R.ravel()),
                                         tuple(_vec(element.find("geometry/mesh").get("scale"), (1, 1, 1)))))
    return meshes, skipped
