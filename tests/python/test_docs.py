"""The equation map names, for each of the paper's eqs. (1)-(30), a symbol that exists in the file it points to."""
import os
import re

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")


def test_every_equation_maps_to_an_existing_symbol():
    text = open(os.path.join(ROOT, "docs", "equations.md")).read()
    rows = re.findall(r"^\| \((\d+)\) \|.*\| `([^`:]+): ([^`]+)` \|$", text, re.M)
    assert sorted(int(n) for n, _, _ in rows) == list(range(1, 31)), "every equation (1)-(30), once"
    for eq, path, symbol in rows:
        full = os.path.join(ROOT, path)
        assert os.path.exists(full), f"eq. ({eq}): {path} does not exist"
        assert symbol in open(full).read(), f"eq. ({eq}): '{symbol}' is not in {path}"


def test_no_reference_outside_the_repository():
    for base in ("cpp", "python", "tests", "examples"):
        for dirpath, _, files in os.walk(os.path.join(ROOT, base)):
            for f in files:
                if f.endswith((".cpp", ".hpp", ".py", ".toml", ".txt")):
                    assert ".." + "/shared" not in open(os.path.join(dirpath, f), errors="ignore").read(), f


def test_docs_build_with_warnings_as_errors(tmp_path):
    """The Sphinx site (docs/): the Markdown pages, the Python API from the docstrings, the C++ API from the
    headers, built with -W so that a broken reference or docstring fails here."""
    import subprocess
    import sys

    import pytest

    pytest.importorskip("sphinx")
    pytest.importorskip("myst_parser")
    r = subprocess.run([sys.executable, "-m", "sphinx", "-W", "-q", "-b", "html", os.path.join(ROOT, "docs"),
                        str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-3000:]
    for page in ["index", "architecture", "tutorial", "scenario_reference", "paper_example", "equations",
                 "performance", "python_api", "cpp_api"]:
        assert (tmp_path / f"{page}.html").exists(), page
    api = (tmp_path / "python_api.html").read_text()
    assert "Controller" in api and "PlaneEstimator" in api and "dask_map" in api
    assert "update" in (tmp_path / "cpp_api.html").read_text()
