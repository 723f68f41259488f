find_package(GTest REQUIRED)
add_executable(octrace_tests
  unit/tables_test.cpp unit/triangle_test.cpp unit/ply_test.cpp unit/npy_test.cpp unit/octree_structure_test.cpp
  unit/octree_file_test.cpp unit/procedural_test.cpp unit/cli_test.cpp unit/cli_input_test.cpp unit/stl_off_test.cpp unit/gltf_test.cpp unit/walk_step_test.cpp unit/fuzz_regression_test.cpp unit/ray_order_test.cpp unit/triangle_filter_test.cpp unit/reference_test.cpp unit/leaf_blocks_test.cpp unit/ray_grid_test.cpp
  property/traverse_random_test.cpp property/traverse_degenerate_test.cpp property/real_mesh_test.cpp property/embree_test.cpp property/concurrency_test.cpp
  property/walk_lanes_test.cpp property/tile_descent_test.cpp property/slab_test.cpp property/bounds_map_test.cpp property/dop_test.cpp property/sixteen_test.cpp
  property/contract_test.cpp property/reorder_test.cpp property/scene_test.cpp property/skip_test.cpp property/kernels_test.cpp
  property/closest_points_test.cpp)
target_include_directories(octrace_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(octrace_tests PRIVATE octrace_apps fmt::fmt GTest::gtest GTest::gtest_main)
target_compile_definitions(octrace_tests PRIVATE OCTRACE_MESH_DIR="${PROJECT_SOURCE_DIR}/../shared/meshes"
                                               OCTRACE_CLI="$<TARGET_FILE:octrace_cli>"
                                               OCTRACE_FUZZ_REGRESSIONS="${PROJECT_SOURCE_DIR}/fuzz/regressions")
target_link_libraries(octrace_tests PRIVATE ZLIB::ZLIB)
add_dependencies(octrace_tests octrace_cli)

# One binary, two labels: fast unit tests and the ray-by-ray property tests. The property tests
# run as shards (GoogleTest's own sharding) so that `ctest -j` spreads them over the cores: as one
# test they were the suite's long pole, 9.4 of the CI's 22 minutes under the sanitizers.
add_test(NAME unit COMMAND octrace_tests --gtest_filter=-*Property*)
set_tests_properties(unit PROPERTIES LABELS unit)
set(property_shards 6)
math(EXPR last_shard "${property_shards} - 1")
foreach(shard RANGE ${last_shard})
  add_test(NAME property_${shard} COMMAND octrace_tests --gtest_filter=*Property*)
  set_tests_properties(property_${shard} PROPERTIES LABELS property
                       ENVIRONMENT "GTEST_TOTAL_SHARDS=${property_shards};GTEST_SHARD_INDEX=${shard}")
endforeach()

# The GPU backends against the CPU (label gpu): the program exits 77, which ctest reports as
# skipped, where octrace has no CUDA or the machine no device.
add_executable(octrace_gpu_tests gpu/gpu_test.cpp)
target_include_directories(octrace_gpu_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(octrace_gpu_tests PRIVATE octrace_apps GTest::gtest)
target_compile_definitions(octrace_gpu_tests PRIVATE OCTRACE_MESH_DIR="${PROJECT_SOURCE_DIR}/../shared/meshes")
add_test(NAME gpu COMMAND octrace_gpu_tests)
set_tests_properties(gpu PROPERTIES LABELS gpu SKIP_RETURN_CODE 77)

# The kernels of each instruction set stay apart from the rest of the binary (tests/isa_symbols.sh):
# on the objects each set is compiled into and on the linked programs.
if(OCTRACE_KERNEL_LEVELS)
  set(isa_objects "")
  foreach(isa IN LISTS OCTRACE_KERNEL_LEVELS)
    list(APPEND isa_objects --isa ${isa} $<TARGET_OBJECTS:octrace_kernels_${isa}>)
  endforeach()
  foreach(program IN ITEMS octrace_cli octrace_tests)
    add_test(NAME isa_symbols_${program} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/isa_symbols.sh $<TARGET_FILE:${program}> ${isa_objects})
    set_tests_properties(isa_symbols_${program} PROPERTIES LABELS unit)
  endforeach()
endif()
