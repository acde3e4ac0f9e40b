#!/usr/bin/env bash
# Builds and runs the C++ benchmarks (needs scripts/install.sh first). Pinocchio, from the pin wheel, is
# measured in the same run as the reference.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build/bench -G Ninja -DLEGSTIFF_BUILD_BENCHMARKS=ON -DPython_EXECUTABLE="$PWD/.venv/bin/python" >/dev/null
cmake --build build/bench -j"$(nproc)"
for b in build/bench/bench/bench_*; do
  echo "== $b"
  "$b" --benchmark_counters_tabular=true
done
