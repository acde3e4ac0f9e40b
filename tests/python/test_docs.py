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
