#!/usr/bin/env bash
# The C++ tests under AddressSanitizer and UndefinedBehaviorSanitizer (needs scripts/install.sh first; .ci/run calls
# it after the main tests). Findings fail the run: they are fixed, not suppressed. The malloc-counting tests keep
# counting through the sanitizer's allocation hooks (tests/cpp/alloc_counter.cpp).
set -euo pipefail
cd "$(dirname "$0")/.."
py="$PWD/.venv/bin/python"
eiquadprog_dir=$("$py" -c "import importlib.metadata as m; print(m.distribution('eiquadprog').locate_file('cmeel.prefix/lib/cmake/eiquadprog'))")
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
cmake -S . -B build/asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLEGSTIFF_BUILD_TESTS=ON \
  -DPython_EXECUTABLE="$py" -Deiquadprog_DIR="$eiquadprog_dir" \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build build/asan -j"$(nproc)" --target legstiff_tests legstiff_no_malloc_tests
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
# The gtest cases only: pytest and the standalone install have their own runs in the main job.
ctest --test-dir build/asan --output-on-failure -E "^(pytest|cpp_standalone_example)$"
