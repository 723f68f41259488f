# A program using the installed octrace: cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.22)
project(octrace_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(octrace 0.1 REQUIRED)
add_executable(first_hits first_hits.cpp)
target_link_libraries(first_hits PRIVATE octrace::octrace)
