#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) and runs each for FUZZ_SECONDS (default 12)
# from the seed corpus in fuzz/corpus/, as many at once as there are cores. New inputs go to a
# scratch folder, never into the repository. A crash fails the run; its input is kept in
# build-fuzz/artifacts/ to become a regression test in fuzz/regressions/.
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
# One target a core at a time: each libFuzzer run is a single process on one thread.
fuzz_one() {
  local target=$1 scratch max_len=4096
  scratch=$(mktemp -d)
  [ "$target" = oct ] && max_len=16384  # the seed with faces of sixteen neighbors is 12.7 KB
  local status=0
  ./build-fuzz/fuzz/fuzz_${target} -max_total_time="$seconds" -max_len=$max_len -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
    -artifact_prefix=build-fuzz/artifacts/${target}- "$scratch" fuzz/corpus/${target} >build-fuzz/fuzz_${target}.log 2>&1 || status=$?
  rm -rf "$scratch"
  echo "$status" >build-fuzz/fuzz_${target}.status
}
targets="ply obj stl off gltf oct npy"
for target in $targets; do
  while [ "$(jobs -rp | wc -l)" -ge "$(nproc)" ]; do wait -n || true; done
  echo "fuzz_${target}: ${seconds} s"
  fuzz_one "$target" &
done
wait
failed=0
for target in $targets; do
  echo "fuzz_${target}:"
  grep -E "^stat::number_of_executed_units|ERROR|SUMMARY" build-fuzz/fuzz_${target}.log || true
  status=$(cat build-fuzz/fuzz_${target}.status)
  if [ "$status" -ne 0 ]; then echo "fuzz_${target} failed (exit $status); see build-fuzz/artifacts/ and build-fuzz/fuzz_${target}.log" >&2; failed=1; fi
done
exit $failed
