#!/usr/bin/env bash
# The one prepared check for a machine with a CUDA GPU (issue 14), in two halves:
#
#   scripts/gpu-check.sh bundle   here, where the Debian libraries are: builds octrace with its
#                                 CUDA backends and copies the binaries, with every shared
#                                 library they load that is not the C library's, into
#                                 gpu-bundle/ (ignored by git; carry it to the GPU machine).
#   scripts/gpu-check.sh run      there: the CPU kernel tests on that host's CPU (AVX-512 where it
#                                 has it, which a development machine may lack), the GPU tests (CUDA against CPU, ray by ray), the
#                                 kernels under compute-sanitizer's memcheck on a small scene,
#                                 and `octrace bench` with the CPU octree and the CUDA kernels on
#                                 the Stanford meshes (when ../shared/meshes or gpu-bundle/meshes
#                                 has them) and the built-in 350k scene. Output under ${OUT:-gpu-check-out}.
#
# The GPU machine's image has nvcc, CMake and the driver but not the Debian -dev packages, hence
# the bundle. Its whole run takes a few minutes; give it a timeout that leaves room for a rerun.
set -euo pipefail
cd "$(dirname "$0")/.."
bundle=gpu-bundle

case "${1:-}" in
  bundle)
    # Without Embree: its 44 MB library would not fit the 64 MiB that travels, and the GPU bench
    # compares the kernels with the CPU octree.
    cmake -S . -B build-gpu -DCMAKE_BUILD_TYPE=Release -DOCTRACE_NATIVE=OFF -DCMAKE_DISABLE_FIND_PACKAGE_embree=ON \
      -DCMAKE_CUDA_ARCHITECTURES="80-real;90" >/dev/null
    cmake --build build-gpu -j"$(nproc)" --target octrace_cli octrace_gpu_tests octrace_tests
    rm -rf "$bundle" && mkdir -p "$bundle/lib" "$bundle/meshes"
    cp build-gpu/octrace build-gpu/tests/octrace_gpu_tests build-gpu/tests/octrace_tests "$bundle/"
    for binary in "$bundle/octrace" "$bundle/octrace_gpu_tests" "$bundle/octrace_tests"; do
      ldd "$binary" | awk '/=> \// {print $3}' | grep -vE '/(libc|libm|libdl|libpthread|librt|ld-linux[^/]*)\.so' |
        xargs -r cp -L -t "$bundle/lib/"
    done
    for mesh in bun_zipper_le.ply dragon_vrip_le.ply; do
      [ -f "../shared/meshes/$mesh" ] && cp "../shared/meshes/$mesh" "$bundle/meshes/"
    done
    grep -qx "/$bundle/" .git/info/exclude 2>/dev/null || echo "/$bundle/" >>.git/info/exclude
    du -sh "$bundle"
    ;;
  run)
    out=${OUT:-gpu-check-out}
    mkdir -p "$out"
    export LD_LIBRARY_PATH="$PWD/$bundle/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
    octrace="$bundle/octrace"
    nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv | tee "$out/gpu.txt"
    # 0. The CPU kernels of that host, every set it runs (AVX-512 there, most likely, which a
    #    development machine may lack), against the brute force and each other.
    "$octrace" info builtin --triangles 10000 | grep "CPU kernels" | tee "$out/cpu-kernels.txt"
    { (cd "$bundle" && OCTRACE_MESH_DIR=meshes ./octrace_tests --gtest_filter='PropertyKernels.*:PropertyWalkLanes.*:PropertyTileDescent.*:PropertySixteen.*:TriangleFilter.*:LeafBlocks.*') 2>&1 ||
      echo "octrace: the CPU kernel tests FAILED"; } | tail -5 | tee "$out/cpu-kernel-tests.txt"
    # 1. CUDA against CPU, ray by ray. Exit 77 means no device: that is a failure here.
    (cd "$bundle" && OCTRACE_MESH_DIR=meshes ./octrace_gpu_tests) 2>&1 | tee "$out/gpu-tests.txt"
    # 2. memcheck on a small scene: both kernels, nearest and any hit.
    for backend in cuda-octree cuda-bvh cuda-bvh-persistent; do
      compute-sanitizer --tool memcheck --error-exitcode 1 "$octrace" render builtin --triangles 20000 --backend "$backend" \
        --width 128 --height 128 --repeat 1 -o "$out/sanitized-$backend.png" 2>&1 | tail -3 | tee -a "$out/memcheck.txt"
    done
    # 3. Table 3 as the GPU gives it.
    meshes=()
    for mesh in bun_zipper_le.ply dragon_vrip_le.ply; do
      for dir in ../shared/meshes "$bundle/meshes"; do
        if [ -f "$dir/$mesh" ]; then meshes+=("$dir/$mesh"); break; fi
      done
    done
    "$octrace" bench "${meshes[@]}" builtin --workloads primary,shadow,ao,diffuse \
      --backends octree,cuda-octree,cuda-bvh,cuda-bvh-persistent --repeat 5 --json "$out/bench-gpu.json" 2>&1 | tee "$out/bench-gpu.md"
    ;;
  *)
    echo "usage: scripts/gpu-check.sh bundle   (here: build and bundle)" >&2
    echo "       scripts/gpu-check.sh run      (on the GPU machine, with gpu-bundle/ carried)" >&2
    exit 2
    ;;
esac
