#!/usr/bin/env bash
# The C++ tests and the Python tests under AddressSanitizer and UndefinedBehaviorSanitizer (needs scripts/install.sh
# first; .ci/run calls it after the main tests). Findings fail the run: they are fixed, not suppressed. The
# malloc-counting tests keep counting through the sanitizer's allocation hooks (tests/cpp/alloc_counter.cpp).
set -euo pipefail
cd "$(dirname "$0")/.."
py="$PWD/.venv/bin/python"
eiquadprog_dir=$("$py" -c "import importlib.metadata as m; print(m.distribution('eiquadprog').locate_file('cmeel.prefix/lib/cmake/eiquadprog'))")
# pybind11 for the instrumented module, kept beside the build rather than in .venv.
"$py" -m pip install -q --target build/asan-tools "pybind11>=2.12"
# Assertions on (no NDEBUG): Eigen's index and size checks run beside the sanitizers over every test. -g1 gives the
# reports their lines at about 60% of the build time of -g (240 s to 148 s on the bindings). The allocation-forbidding
# binary is the main job's: its paths are legstiff_tests' malloc-guard cases, which run here.
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
cmake -S . -B build/asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1" \
  -DLEGSTIFF_BUILD_TESTS=ON -DLEGSTIFF_BUILD_PYTHON=ON \
  -DPython_EXECUTABLE="$py" -Deiquadprog_DIR="$eiquadprog_dir" \
  -Dpybind11_DIR="$PWD/build/asan-tools/pybind11/share/cmake/pybind11" \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build build/asan -j"$(nproc)" --target legstiff_tests _core
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
# The gtest cases: pytest runs below, the standalone install in the main job.
ctest --test-dir build/asan --output-on-failure -j"$(nproc)" -E "^(pytest|cpp_standalone_example|legstiff_no_malloc_tests_NOT_BUILT)$"

# pytest on the instrumented module: the sources of python/legstiff with that _core, ahead of the installed one on
# PYTHONPATH (subprocesses, the CLI's and Dask's workers, inherit it), and the sanitizer runtimes preloaded into the
# uninstrumented interpreter. Leak checking is off there: CPython keeps its interned objects at exit.
pkg="$PWD/build/asan/pkg"
rm -rf "$pkg" && mkdir -p "$pkg" && cp -r python/legstiff "$pkg/" && cp build/asan/_core*.so "$pkg/legstiff/"
export LD_PRELOAD="$(gcc -print-file-name=libasan.so):$(gcc -print-file-name=libubsan.so)"
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1:strict_string_checks=1"
export PYTHONPATH="$pkg"
"$py" -c "import legstiff._core as c, sys; sys.exit(0 if c.__file__.startswith('$pkg') else 'not the instrumented module: ' + c.__file__)"
# Left out: the nine closed-loop runs of a minute or more under the sanitizers (MuJoCo campaigns and long engine
# runs, the serial and Dask campaigns). They repeat the controller, simulator and planner paths the other tests
# take, and would double this job; the main job runs them.
"$py" -m pytest -q -p no:cacheprovider -n auto --dist worksteal tests/python \
  --deselect tests/python/test_mujoco.py::test_campaign_variants_that_pass_in_legstiff_pass_in_mujoco \
  --deselect tests/python/test_mujoco.py::test_force_goal_holds_in_an_unknown_environment \
  --deselect tests/python/test_mujoco.py::test_cli_engine_mujoco_writes_its_section \
  --deselect tests/python/test_mujoco.py::test_b1_holds_the_force_on_mujoco_default_soft_feet \
  --deselect tests/python/test_mujoco.py::test_a_run_that_diverges_before_the_reference_starts_is_measured_not_raised \
  --deselect tests/python/test_campaign.py::test_campaign_classes_every_variant \
  --deselect tests/python/test_campaign.py::test_campaign_on_a_dask_cluster_equals_the_serial_run
