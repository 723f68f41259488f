#!/usr/bin/env bash
# README command 2: build, then run every test: the release build's suite (ctest labels unit,
# property and gpu), examples/cpp built against the installed C++ package, the Python package's
# tests (built with pip in a virtual environment), a short libFuzzer run of each reader, and the
# suite again under AddressSanitizer and UndefinedBehaviorSanitizer.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh --tests
scripts/build.sh
ctest --test-dir build --output-on-failure -j"$(nproc)"
scripts/cpp-package.sh
scripts/python.sh
scripts/fuzz.sh
cmake --preset sanitize >/dev/null
cmake --build build-sanitize -j"$(nproc)"
ctest --test-dir build-sanitize --output-on-failure -j"$(nproc)"
