# libFuzzer targets (clang only: configure with the `fuzz` preset). scripts/fuzz.sh runs each
# briefly from the seed corpus in fuzz/corpus/; inputs that once crashed live in
# fuzz/regressions/ and are replayed by the test suite.
foreach(target ply obj stl off gltf oct npy)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_include_directories(fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(fuzz_${target} PRIVATE octrace ZLIB::ZLIB)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
