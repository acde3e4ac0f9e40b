"""Robots built in code."""
from ._core import paper_quadruped, paper_quadruped_q0  # noqa: F401
