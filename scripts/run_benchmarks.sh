#!/usr/bin/env bash
# Builds and runs the C++ benchmarks (needs scripts/install.sh first). Pinocchio, from the pin wheel, is
# measured in the same binary and run as the reference.
#   bash scripts/run_benchmarks.sh [--with-tsid] [--native]
# --with-tsid also builds TSID's full loop beside ours: PyPI's libtsid (an sdist here, about 5 minutes to build
# once) goes into build/tsid-prefix, which later runs reuse.
# --native also builds bench_controller for this CPU (LEGSTIFF_NATIVE: -march=native, without AVX-512) in
# build/bench-native and runs it after the portable build, which stays the reference figure.
set -euo pipefail
cd "$(dirname "$0")/.."
with_tsid=0
native=0
for arg in "$@"; do
  case "$arg" in
    --with-tsid) with_tsid=1 ;;
    --native) native=1 ;;
    *) echo "run_benchmarks.sh: unknown option '$arg' (known: --with-tsid, --native)" >&2; exit 2 ;;
  esac
done
py="$PWD/.venv/bin/python"
# Pinocchio's CMake package needs the urdfdom headers, which the pin wheel does not bring.
"$py" -m pip install -q "cmeel-urdfdom-headers>=1"
eiquadprog_dir=$("$py" -c "import importlib.metadata as m; print(m.distribution('eiquadprog').locate_file('cmeel.prefix/lib/cmake/eiquadprog'))")
tsid_prefix=""
if [ "$with_tsid" = 1 ]; then
  if [ ! -f build/tsid-prefix/cmeel.prefix/lib/cmake/tsid/tsidConfig.cmake ]; then
    # The same pin and eiquadprog as the venv's: libtsid alone, without its dependencies.
    "$py" -m pip install -q --no-deps --target build/tsid-prefix "libtsid==1.10.0"
  fi
  tsid_prefix="$PWD/build/tsid-prefix/cmeel.prefix"
fi
cmake -S . -B build/bench -G Ninja -DLEGSTIFF_BUILD_BENCHMARKS=ON -DPython_EXECUTABLE="$py" \
  -Deiquadprog_DIR="$eiquadprog_dir" -DLEGSTIFF_TSID_PREFIX="$tsid_prefix" >/dev/null
cmake --build build/bench -j"$(nproc)"
# libtsid's own dependencies (octomap, coal, ...) live in the venv's cmeel prefix.
cmeel_lib=$("$py" -c "import importlib.metadata as m; print(m.distribution('libpinocchio').locate_file('cmeel.prefix/lib'))")
while read -r name; do
  echo "== build/bench/bench/$name"
  LD_LIBRARY_PATH="$cmeel_lib" "build/bench/bench/$name" --benchmark_counters_tabular=true
done < build/bench/bench/benchmarks.txt
if [ "$native" = 1 ]; then
  cmake -S . -B build/bench-native -G Ninja -DLEGSTIFF_BUILD_BENCHMARKS=ON -DLEGSTIFF_NATIVE=ON \
    -DPython_EXECUTABLE="$py" -Deiquadprog_DIR="$eiquadprog_dir" >/dev/null
  cmake --build build/bench-native -j"$(nproc)" --target bench_controller
  echo "== build/bench-native/bench/bench_controller (LEGSTIFF_NATIVE; the portable figures above are the reference)"
  LD_LIBRARY_PATH="$cmeel_lib" build/bench-native/bench/bench_controller --benchmark_counters_tabular=true
fi
