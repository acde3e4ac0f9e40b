#!/usr/bin/env bash
# Builds and runs the C++ benchmarks (needs scripts/install.sh first). Pinocchio, from the pin wheel, is
# measured in the same binary and run as the reference.
set -euo pipefail
cd "$(dirname "$0")/.."
py="$PWD/.venv/bin/python"
# Pinocchio's CMake package needs the urdfdom headers, which the pin wheel does not bring.
"$py" -m pip install -q "cmeel-urdfdom-headers>=1"
eiquadprog_dir=$("$py" -c "import importlib.metadata as m; print(m.distribution('eiquadprog').locate_file('cmeel.prefix/lib/cmake/eiquadprog'))")
cmake -S . -B build/bench -G Ninja -DLEGSTIFF_BUILD_BENCHMARKS=ON -DPython_EXECUTABLE="$py" \
  -Deiquadprog_DIR="$eiquadprog_dir" >/dev/null
cmake --build build/bench -j"$(nproc)"
for b in build/bench/bench/bench_*; do
  echo "== $b"
  "$b" --benchmark_counters_tabular=true
done
