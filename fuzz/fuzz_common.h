// What every fuzz target does with a parsed scene: build, validate and trace a few rays, so
// that hostile input reaches the whole pipeline, not only the reader.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

#include "octrace/error.h"
#include "octrace/octree.h"
#include "../src/cpu/trace.h"

namespace octrace::fuzz {

inline std::string bytes_of(const uint8_t* data, size_t size) { return std::string(reinterpret_cast<const char*>(data), size); }

inline void trace_a_few(const Octree& octree) {
  const Ray rays[] = {{{-10, 0.1f, 0.2f}, 0, {1, 0, 0}, kInf},   {{0.3f, -10, 0.1f}, 0, {0, 1, 0}, kInf},
                      {{0.1f, 0.2f, 0.3f}, 0, {1, 1, 1}, kInf},  {{5, 5, 5}, 0, {-1, -1.1f, -0.9f}, kInf},
                      {{0, 0, 0}, 0, {0, 0, 0}, kInf},          {{0.5f, 0.5f, -1e30f}, 0, {0, 0, 1}, kInf}};
  Hit hits[6];
  trace(octree, rays, hits, 6, {Query::Closest, 1});
  trace(octree, rays, hits, 6, {Query::Any, 1});
}

inline void build_and_trace(const Mesh& mesh) {
  OctreeOptions options;
  options.threads = 1;
  options.max_depth = 8;  // fuzz inputs are small; keep each run fast
  trace_a_few(build_octree(mesh, options));
}

}  // namespace octrace::fuzz
