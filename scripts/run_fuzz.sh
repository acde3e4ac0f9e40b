#!/usr/bin/env bash
# Builds the libFuzzer targets with Clang, ASan and UBSan, and runs each for SECONDS (default 30) from the seed
# corpus in tests/fuzz/corpus (copied, so a run never writes into the tree). Any crash, sanitizer report or abort
# fails the run and leaves the input in build/fuzz/findings. Needs scripts/install.sh first; installs Clang.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-30}"
export DEBIAN_FRONTEND=noninteractive
if ! command -v clang++-14 >/dev/null; then
  apt-get install -y -qq --no-install-recommends clang-14 libclang-rt-14-dev >/dev/null
fi
py="$PWD/.venv/bin/python"
eiquadprog_dir=$("$py" -c "import importlib.metadata as m; print(m.distribution('eiquadprog').locate_file('cmeel.prefix/lib/cmake/eiquadprog'))")
# Assertions stay on (no NDEBUG), so an index Eigen checks is a finding; line tables are enough for the reports and
# cost a fraction of full debug information to build.
flags="-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
cmake -S . -B build/fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -gline-tables-only" \
  -DCMAKE_CXX_COMPILER=clang++-14 \
  -DLEGSTIFF_BUILD_FUZZERS=ON -Deiquadprog_DIR="$eiquadprog_dir" -DCMAKE_CXX_FLAGS="$flags" >/dev/null 2>&1
cmake --build build/fuzz -j"$(nproc)" --target fuzz_urdf fuzz_controller fuzz_qp >/dev/null
mkdir -p build/fuzz/findings
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
for target in urdf controller qp; do
  work="build/fuzz/corpus/$target"
  mkdir -p "$work"
  cp -n tests/fuzz/corpus/"$target"/* "$work"/
  dict=()
  [ -f "tests/fuzz/$target.dict" ] && dict=(-dict="tests/fuzz/$target.dict")
  echo "fuzz_$target: ${seconds} s"
  "build/fuzz/tests/fuzz/fuzz_$target" "$work" "${dict[@]}" -max_total_time="$seconds" -max_len=4096 -timeout=10 \
    -artifact_prefix=build/fuzz/findings/"$target"- -print_final_stats=1 2>&1 | tail -12
  test "${PIPESTATUS[0]}" -eq 0
done
# The scenario reader, from Python, with atheris (PyPI).
"$py" -c "import atheris" 2>/dev/null || "$py" -m pip install -q atheris
work=build/fuzz/corpus/scenario
mkdir -p "$work"
cp -n tests/fuzz/corpus/scenario/* "$work"/
echo "fuzz_scenario: ${seconds} s"
"$py" tests/fuzz/fuzz_scenario.py "$work" -max_total_time="$seconds" -max_len=8192 -timeout=20 \
  -artifact_prefix=build/fuzz/findings/scenario- -print_final_stats=1 2>&1 | tail -8
test "${PIPESTATUS[0]}" -eq 0
