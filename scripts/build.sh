#!/usr/bin/env bash
# Configures and builds the release preset (dependencies first).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
cmake --preset release >/dev/null
cmake --build build -j"$(nproc)"
