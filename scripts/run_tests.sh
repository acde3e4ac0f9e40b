#!/usr/bin/env bash
# Sets everything up (scripts/install.sh), builds the C++ tests, and runs them with the Python tests under ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
py="$PWD/.venv/bin/python"
# The tests link the eiquadprog that the Python package itself was built against.
eiquadprog_dir=$("$py" -c "import importlib.metadata as m; print(m.distribution('eiquadprog').locate_file('cmeel.prefix/lib/cmake/eiquadprog'))")
cmake -S . -B build/tests -G Ninja -DLEGSTIFF_BUILD_TESTS=ON -DPython_EXECUTABLE="$py" \
  -Deiquadprog_DIR="$eiquadprog_dir" >/dev/null
cmake --build build/tests -j"$(nproc)"
# In parallel: pytest and the standalone install are the long entries, and each leaves a core idle at times.
ctest --test-dir build/tests --output-on-failure -j"$(nproc)"
