#!/usr/bin/env bash
# Sets everything up (scripts/install.sh), builds the C++ tests, and runs them with the Python tests under ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
cmake -S . -B build/tests -G Ninja -DLEGSTIFF_BUILD_TESTS=ON -DPython_EXECUTABLE="$PWD/.venv/bin/python" >/dev/null
cmake --build build/tests -j"$(nproc)"
ctest --test-dir build/tests --output-on-failure
