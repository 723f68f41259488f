#!/usr/bin/env bash
# The installed C++ package used as another project would use it: `cmake --install` of the
# release build into build/install, then examples/cpp configured with find_package(octrace),
# built and run on the built-in scene.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --install build --prefix build/install >/dev/null
cmake -S examples/cpp -B build/example -DCMAKE_PREFIX_PATH="$PWD/build/install" >/dev/null
cmake --build build/example -j"$(nproc)" >/dev/null
build/install/bin/octrace scene --triangles 10000 -o build/example/blob.ply >/dev/null 2>&1
out=$(build/example/first_hits build/example/blob.ply)
echo "$out" | grep -q "at t = " || { echo "examples/cpp: no hit on the built-in scene:"; echo "$out"; exit 1; } >&2
echo "examples/cpp against the installed package: $(echo "$out" | grep -c 'at t = ') of 8 rays hit"
