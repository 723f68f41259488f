#!/usr/bin/env bash
# README command 2: build, then run every test (unit and property labels).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
ctest --test-dir build --output-on-failure
