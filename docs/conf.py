"""Sphinx configuration: Markdown pages (MyST), the Python API from the installed package's docstrings, and the C++
API generated from the headers (gen_cpp_api.py), and the scenario reference from its checks
(gen_scenario_reference.py), both run on every build."""
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
os.environ.setdefault("MUJOCO_GL", "egl")
subprocess.run([sys.executable, os.path.join(HERE, "gen_cpp_api.py")], check=True)
subprocess.run([sys.executable, os.path.join(HERE, "gen_scenario_reference.py")], check=True)

project = "legstiff"
author = "the legstiff developers"
extensions = ["myst_parser", "sphinx.ext.autodoc"]
source_suffix = {".md": "markdown"}
master_doc = "index"
exclude_patterns = ["_build"]
html_theme = "alabaster"
autodoc_member_order = "bysource"
autodoc_typehints = "none"
myst_heading_anchors = 3
suppress_warnings = ["myst.header"]


def _plain(app, what, name, obj, options, lines):
    """The docstrings are plain text (|x| is a norm here, not a substitution): shown as written."""
    if lines:
        lines[:] = ["::", ""] + ["   " + line for line in lines] + [""]


def setup(app):
    app.connect("autodoc-process-docstring", _plain)
