#!/usr/bin/env bash
# README command 1: build, then render the built-in scene (350k triangles) to octrace.png and
# print rays/s. Extra arguments go to `octrace render` (e.g. a mesh path, --shade cells).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
./build/octrace render -o octrace.png "$@"
