#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) and runs each for FUZZ_SECONDS (default 12)
# from the seed corpus in fuzz/corpus/. New inputs go to a scratch folder, never into the
# repository. A crash fails the run; its input is kept in build-fuzz/artifacts/ to become a
# regression test in fuzz/regressions/.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v clang++ >/dev/null; then
  echo "octrace: fuzzing needs clang (apt-get install clang libclang-rt-14-dev)" >&2
  exit 1
fi
cmake --preset fuzz >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target fuzz_ply fuzz_obj fuzz_stl fuzz_off fuzz_gltf fuzz_oct fuzz_npy
seconds=${FUZZ_SECONDS:-12}
mkdir -p build-fuzz/artifacts
for target in ply obj stl off gltf oct npy; do
  scratch=$(mktemp -d)
  echo "fuzz_${target}: ${seconds} s"
  status=0
  max_len=4096
  [ "$target" = oct ] && max_len=16384  # the seed with faces of sixteen neighbors is 14.5 KB
  ./build-fuzz/fuzz/fuzz_${target} -max_total_time="$seconds" -max_len=$max_len -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
    -artifact_prefix=build-fuzz/artifacts/${target}- "$scratch" fuzz/corpus/${target} >build-fuzz/fuzz_${target}.log 2>&1 || status=$?
  grep -E "^stat::number_of_executed_units|ERROR|SUMMARY" build-fuzz/fuzz_${target}.log || true
  rm -rf "$scratch"
  if [ "$status" -ne 0 ]; then echo "fuzz_${target} failed (exit $status); see build-fuzz/artifacts/" >&2; exit 1; fi
done
