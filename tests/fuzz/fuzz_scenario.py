"""atheris target: any byte string as a scenario file is either loaded (and its stance, plane and target built),
or rejected with ScenarioError, the one-line message the CLI prints. Any other exception is a finding.

    .venv/bin/python tests/fuzz/fuzz_scenario.py tests/fuzz/corpus/scenario -max_total_time=30
"""
import sys

import atheris

with atheris.instrument_imports():
    from legstiff import scenario


def one(data: bytes) -> None:
    # Through the library's own reader, as `legstiff run FILE` reads a file.
    try:
        doc = scenario.loads_toml(data.decode("utf-8", errors="replace"), "<fuzz>")
        sc = scenario.from_dict(doc, ".", "<fuzz>", "fuzz")
        sc.build()
    except scenario.ScenarioError:
        pass


if __name__ == "__main__":
    atheris.Setup(sys.argv, one)
    atheris.Fuzz()
