cmake_minimum_required(VERSION 3.22)
project(octrace VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Off: one binary for every x86-64, its traversal kernels compiled for each instruction set
# and chosen at run time (src/cpu/kernels.h). On: everything for this machine's CPU alone.
option(OCTRACE_NATIVE "Optimize for this machine's CPU alone (-march=native)" OFF)
# Tests, the command line and the benchmarks are built when octrace is the project being built,
# not when another project adds it with add_subdirectory() or FetchContent.
option(OCTRACE_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(OCTRACE_APPS "Build the octrace command line and the micro benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(OCTRACE_FUZZ "Build the libFuzzer targets (clang)" OFF)
option(OCTRACE_PYTHON "Build the Python package's compiled core (python/, nanobind)" OFF)
option(OCTRACE_CUDA_CHECK "Build the CUDA backends and check the device code with nvcc when a CUDA compiler is found" ON)

# Every backend must give bit-identical answers (tests compare them ray by ray), so the
# compiler may not fuse a*b+c differently in different inlining contexts.
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wall> $<$<COMPILE_LANGUAGE:CXX>:-Wextra>)
if(OCTRACE_NATIVE)
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-march=native>)
endif()

find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(TinyGLTF REQUIRED)
# xxHash is used header-only (XXH_INLINE_ALL, the .oct checksums: src/octree/file_checksum.h).
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
# Embree is a baseline, not a requirement: without it the embree backends say so.
find_package(embree 3 QUIET)
if(embree_FOUND)
  message(STATUS "octrace: Embree ${embree_VERSION} found: backends embree and embree8 enabled")
else()
  message(STATUS "octrace: Embree not found (apt-get install libembree-dev): backends embree and embree8 disabled")
endif()

add_library(octrace STATIC
  src/error.cpp
  src/io/file_io.cpp src/io/ply.cpp src/io/obj.cpp src/io/mesh_io.cpp src/io/npy.cpp
  src/io/stl.cpp src/io/off.cpp src/io/text_lines.cpp src/io/gltf.cpp
  src/scene/procedural.cpp src/scene/scene.cpp src/scene/leaf_blocks.cpp src/scene/closest_points.cpp
  src/octree/build_tree.cpp src/octree/subdivide.cpp src/octree/pack.cpp src/octree/build.cpp src/octree/derive.cpp src/octree/hierarchy.cpp src/octree/bounds_map.cpp src/octree/validate.cpp
  src/octree/octree_file.cpp src/octree/statistics.cpp
  src/cpu/parallel.cpp src/cpu/ray_grid.cpp src/cpu/ray_sort.cpp src/cpu/trace.cpp src/cpu/all_hits.cpp src/cpu/kernel_choice.cpp
  src/cpu/kernels.cpp src/cpu/walk_lanes.cpp src/cpu/start_lanes.cpp src/cpu/tile_descent.cpp
  src/bvh/build_bvh.cpp src/backends/backends.cpp src/backends/embree_backend.cpp)
target_include_directories(octrace PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
                           PRIVATE src ${XXHASH_INCLUDE_DIR})
# Public, so that it travels with the installed target: a program that inlines the host+device
# headers must round as the library does.
target_compile_options(octrace PUBLIC $<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off>)
target_link_libraries(octrace PUBLIC Threads::Threads PRIVATE ZLIB::ZLIB tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF)
# The traversal kernels once more for each x86-64 level above the baseline, each in its own
# namespace (OCTRACE_ISA, device/config.h), chosen by cpuid at run time (src/cpu/kernels.h).
set(OCTRACE_KERNEL_SOURCES src/cpu/kernels.cpp src/cpu/walk_lanes.cpp src/cpu/start_lanes.cpp src/cpu/tile_descent.cpp)
set(OCTRACE_KERNEL_LEVELS "")
if(NOT OCTRACE_NATIVE AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(OCTRACE_KERNEL_LEVELS avx2 avx512)
endif()
set(OCTRACE_ARCH_avx2 x86-64-v3)    # AVX2, FMA (never fused: -ffp-contract=off), BMI1/2, LZCNT, MOVBE
set(OCTRACE_ARCH_avx512 x86-64-v4)  # and AVX-512 F, BW, CD, DQ, VL
foreach(isa IN LISTS OCTRACE_KERNEL_LEVELS)
  add_library(octrace_kernels_${isa} OBJECT ${OCTRACE_KERNEL_SOURCES})
  target_include_directories(octrace_kernels_${isa} PRIVATE include src)
  target_compile_options(octrace_kernels_${isa} PRIVATE -march=${OCTRACE_ARCH_${isa}} -ffp-contract=off)
  target_compile_definitions(octrace_kernels_${isa} PRIVATE OCTRACE_ISA=isa_${isa} OCTRACE_ISA_ENTRY=${isa}_kernels
                             OCTRACE_ISA_NAME="${isa}")
  set_target_properties(octrace_kernels_${isa} PROPERTIES POSITION_INDEPENDENT_CODE ON UNITY_BUILD OFF)
  target_sources(octrace PRIVATE $<TARGET_OBJECTS:octrace_kernels_${isa}>)
endforeach()
if(OCTRACE_KERNEL_LEVELS)
  target_compile_definitions(octrace PRIVATE OCTRACE_HAVE_ISA_KERNELS)
elseif(OCTRACE_NATIVE)
  set_source_files_properties(src/cpu/kernels.cpp PROPERTIES COMPILE_DEFINITIONS OCTRACE_ISA_NAME="native")
endif()
if(embree_FOUND)
  target_link_libraries(octrace PRIVATE embree)
  target_compile_definitions(octrace PRIVATE OCTRACE_HAVE_EMBREE)
endif()

if(OCTRACE_APPS)
  find_package(fmt REQUIRED)
  find_package(CLI11 REQUIRED)
  find_path(STB_INCLUDE_DIR stb/stb_image_write.h REQUIRED)
  find_library(STB_LIBRARY stb REQUIRED)
  # What the command line, the benchmarks and the tests share beyond the library: cameras, ray
  # orders and workloads, shading, the bitmap font, image files (stb).
  add_library(octrace_apps STATIC
    apps/render/camera.cpp apps/render/shade.cpp apps/render/workloads.cpp apps/render/text.cpp apps/render/ray_order.cpp
    apps/render/image.cpp)
  target_include_directories(octrace_apps PUBLIC apps src PRIVATE ${STB_INCLUDE_DIR})
  target_link_libraries(octrace_apps PUBLIC octrace PRIVATE ${STB_LIBRARY})

  add_executable(octrace_cli
    apps/main.cpp apps/common.cpp apps/cmd_build.cpp apps/cmd_render.cpp apps/cmd_trace.cpp apps/cmd_info.cpp
    apps/cmd_scene.cpp apps/cmd_bench.cpp apps/bench_report.cpp apps/answer_check.cpp apps/embree_search.cpp)
  set_target_properties(octrace_cli PROPERTIES OUTPUT_NAME octrace)
  target_link_libraries(octrace_cli PRIVATE octrace_apps fmt::fmt CLI11::CLI11)

  # Google Benchmark micro cases (they report, they do not assert): build/octrace_micro.
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_executable(octrace_micro bench/micro.cpp)
    target_link_libraries(octrace_micro PRIVATE octrace_apps benchmark::benchmark)
    # A developer's tool, never shipped: its own inline copies of the walk's pieces for this
    # machine's CPU, in a namespace of their own (device/config.h).
    target_compile_definitions(octrace_micro PRIVATE OCTRACE_MESH_DIR="${PROJECT_SOURCE_DIR}/../shared/meshes" OCTRACE_ISA=isa_micro)
    target_compile_options(octrace_micro PRIVATE -march=native)
  else()
    message(STATUS "octrace: Google Benchmark not found (apt-get install libbenchmark-dev): no micro benchmarks")
  endif()
endif()


# The GPU backends (cuda/) whenever CMake finds a CUDA compiler: two .cu files that both include
# the device headers' tables.h, with relocatable device code and device-linked, as any CUDA
# program built on the headers would be (nvlink reports a second definition of anything), and a build error
# there fails the build.
include(CheckLanguage)
if(OCTRACE_CUDA_CHECK)
  check_language(CUDA)
endif()
if(OCTRACE_CUDA_CHECK AND CMAKE_CUDA_COMPILER)
  if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
    set(CMAKE_CUDA_ARCHITECTURES 80-real 90)  # A100 and H100 code, and PTX for newer devices
  endif()
  enable_language(CUDA)
  find_package(CUDAToolkit REQUIRED)
  add_library(octrace_cuda STATIC cuda/cuda_backend.cu cuda/tables.cu)
  target_include_directories(octrace_cuda PRIVATE include)
  set_target_properties(octrace_cuda PROPERTIES CUDA_STANDARD 17 CUDA_EXTENSIONS OFF CUDA_SEPARABLE_COMPILATION ON
                        CUDA_RESOLVE_DEVICE_SYMBOLS ON POSITION_INDEPENDENT_CODE ON)
  # No fused multiply-adds, as -ffp-contract=off on the host: the same bits on both.
  target_compile_options(octrace_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false --Werror all-warnings>)
  target_link_libraries(octrace_cuda PUBLIC CUDA::cudart_static)
  target_link_libraries(octrace PRIVATE octrace_cuda)
  set(OCTRACE_HAVE_CUDA ON)
else()
  target_sources(octrace PRIVATE src/backends/no_cuda.cpp)
  set(OCTRACE_HAVE_CUDA OFF)
  message(STATUS "octrace: no CUDA compiler; the CUDA backends are skipped")
endif()

if(OCTRACE_PYTHON)
  set_target_properties(octrace PROPERTIES POSITION_INDEPENDENT_CODE ON)  # linked into a shared module
  add_subdirectory(python)
endif()
include(cmake/install.cmake)
if(OCTRACE_TESTS)
  if(NOT OCTRACE_APPS)
    message(FATAL_ERROR "octrace: the tests run the command line; OCTRACE_TESTS needs OCTRACE_APPS")
  endif()
  enable_testing()
  add_subdirectory(tests)
endif()
if(OCTRACE_FUZZ)
  add_subdirectory(fuzz)
endif()
