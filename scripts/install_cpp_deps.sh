#!/usr/bin/env bash
# Puts the C++ QP solver (eiquadprog, from its PyPI cmeel wheel) into PREFIX, for a C++-only build of legstiff:
#   bash scripts/install_cpp_deps.sh PREFIX
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=PREFIX -DCMAKE_INSTALL_PREFIX=PREFIX && cmake --build build --target install
# pip only unpacks the wheel here; nothing of Python is needed afterwards, at configure, build or run time.
set -euo pipefail
prefix=${1:?usage: install_cpp_deps.sh PREFIX}
version=1.3.2
mkdir -p "$prefix"
prefix=$(cd "$prefix" && pwd)
if [ -f "$prefix/lib/cmake/eiquadprog/eiquadprogConfig.cmake" ]; then
  echo "eiquadprog already in $prefix"
  exit 0
fi
pip_python=${PYTHON:-python3}
# Debian's python3 comes without pip: say so, rather than fail inside pip's own error.
if ! "$pip_python" -m pip --version >/dev/null 2>&1; then
  echo "install_cpp_deps.sh: '$pip_python' has no pip; on Debian: apt-get install python3-pip, or set PYTHON to a" \
       "Python that has it (PYTHON=.venv/bin/python after scripts/install.sh)" >&2
  exit 1
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# --no-deps: eiquadprog's CMake package needs only Eigen, not the cmeel-boost wheel it lists.
"$pip_python" -m pip install -q --no-deps --no-compile --target "$tmp" "eiquadprog==$version"
cp -a "$tmp/cmeel.prefix/." "$prefix/"
echo "eiquadprog $version installed in $prefix"
