#!/usr/bin/env bash
# Builds the Python package (`pip install .`: scikit-build-core, nanobind) into a virtual
# environment, build-python/venv, and runs its tests (python/tests) there. Arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
python=${PYTHON:-python3}
if ! "$python" -c 'import venv, ensurepip, sysconfig, os; assert os.path.exists(sysconfig.get_paths()["include"] + "/Python.h")' 2>/dev/null; then
  if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null; then
    echo "octrace: installing python3-venv python3-dev" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >&2
    apt-get install -y -qq python3-venv python3-dev >&2
  else
    echo "octrace: $python lacks venv or its headers; install them with:  sudo apt-get install python3-venv python3-dev" >&2
    exit 1
  fi
fi
venv=build-python/venv
[ -x "$venv/bin/python" ] || "$python" -m venv "$venv"
# The build's own tools are installed here too, so that pip builds without an isolated copy of them.
"$venv/bin/python" -m pip install -q --disable-pip-version-check numpy pytest "dask[array]" distributed scikit-build-core nanobind ninja
CMAKE_BUILD_PARALLEL_LEVEL=$(nproc) "$venv/bin/python" -m pip install -q --disable-pip-version-check --no-build-isolation .
OCTRACE_CLI=${OCTRACE_CLI:-$PWD/build/octrace} "$venv/bin/python" -m pytest -q python/tests "$@"
