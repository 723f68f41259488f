#!/usr/bin/env bash
# README command 1: build, then render the built-in scene (350k triangles) to octrace.png in
# the current folder and print rays/s. Extra arguments go to `octrace render` (e.g. a mesh
# path, relative to the current folder, and --shade cells); without a scene, the built-in one.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/build.sh"
if [ $# -eq 0 ] || [[ $1 == -* ]]; then set -- builtin "$@"; fi
exec "$root/build/octrace" render -o octrace.png "$@"
