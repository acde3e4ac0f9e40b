#!/usr/bin/env bash
# Installs legstiff and everything it needs on a fresh Debian 12 machine (run as root):
# Debian build dependencies, then a virtual environment at .venv with legstiff and its test references.
set -euo pipefail
cd "$(dirname "$0")/.."

export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
# python3-venv and python3-dev: a minimal Debian 12 has neither (nor, at times, python3 itself), and the venv below
# and the extension's build need them.
apt-get install -y -qq --no-install-recommends \
  python3 python3-venv python3-dev \
  g++ cmake ninja-build pkg-config \
  libeigen3-dev libtinyxml2-dev coinor-libipopt-dev libnlopt-cxx-dev \
  libgtest-dev libbenchmark-dev libegl1 libegl-mesa0 libgl1-mesa-dri >/dev/null

if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install -q ".[test]"
echo "legstiff $(.venv/bin/python -c 'import legstiff; print(legstiff.__version__)') installed in .venv"
