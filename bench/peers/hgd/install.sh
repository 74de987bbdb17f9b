#!/usr/bin/env bash
# Builds HGD (benjym/HGD: void migration in Python with a C++ core) into a
# fresh virtual environment, from a clone fetched for building (never
# committed, never downloaded by this script):
#
#   bench/peers/hgd/install.sh /path/to/HGD-clone [VENV]
#
# VENV defaults to /tmp/hgd-venv. HGD's pyproject.toml uses
# `cmake.minimum-version`, which scikit-build-core 0.8 and later reject,
# hence the pin; its plotter needs matplotlib < 3.9 (`cm.get_cmap`). The
# built module is copied into the clone, whose json/defaults.json5 HGD
# reads from its own tree.
set -euo pipefail
src=${1:?usage: install.sh HGD-CLONE [VENV]}
venv=${2:-/tmp/hgd-venv}
[[ -f "$src/pyproject.toml" && -d "$src/HGD/motion" ]] || { echo "install.sh: $src is not an HGD clone" >&2; exit 2; }
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet 'scikit-build-core<0.8' pyproject-metadata pathspec packaging pybind11 cmake ninja \
    numpy scipy json5 tqdm 'matplotlib<3.9'
"$venv/bin/pip" install --quiet --no-build-isolation --no-deps "$src"
so=$(find "$venv/lib" -name 'd2q4_cpp*.so' | head -n 1)
[[ -n "$so" ]] || { echo "install.sh: the build made no d2q4_cpp module" >&2; exit 1; }
cp "$so" "$src/HGD/motion/"
echo "HGD built: $so (copied into $src/HGD/motion/)"
