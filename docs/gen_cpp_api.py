"""Writes cpp_api.md from the headers in cpp/include/legstiff: per header, its opening comment (what the concept
is) and the header itself, so the reference cannot drift from the code."""
import os
import re

HERE = os.path.dirname(os.path.abspath(__file__))
INCLUDE = os.path.join(HERE, "..", "cpp", "include", "legstiff")


def opening_comment(text: str) -> str:
    lines = []
    for line in text.splitlines():
        if line.startswith("//"):
            lines.append(line[2:].strip())
        elif lines or line.strip():
            break
    return " ".join(lines) or "(no opening comment)"


def main() -> None:
    out = ["# C++ API", "",
           "Generated from the headers of `cpp/include/legstiff` (one header per concept) by `docs/gen_cpp_api.py`. "
           "Link `legstiff::control` for the real-time loop, `legstiff::planning` for the planner and the URDF "
           "reader (README, C++-only install).", ""]
    for name in sorted(os.listdir(INCLUDE)):
        if not name.endswith(".hpp"):
            continue
        text = open(os.path.join(INCLUDE, name)).read()
        out += [f"## `legstiff/{name}`", "", re.sub(r"\s+", " ", opening_comment(text)), "",
                f"```{{literalinclude}} ../cpp/include/legstiff/{name}", ":language: cpp", "```", ""]
    with open(os.path.join(HERE, "cpp_api.md"), "w") as fh:
        fh.write("\n".join(out))


if __name__ == "__main__":
    main()
