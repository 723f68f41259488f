// What `octrace bench` measured, and the three ways it reports it: Markdown tables (the
// paper's Tables 1, 3 and 4), a JSON list (the interface the README documents), a bar chart.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "octrace/backend.h"

namespace octrace::cli {

/// One Embree configuration tried by embree-best.
struct SearchedConfig {
  std::string label;           ///< configuration and ray order
  double trace_ms = 0;         ///< median of the search's repetitions; 0 when rejected
  uint64_t disagreements = 0;
  std::string rejected;        ///< why its answers failed the check, or empty
};

struct BenchRecord {
  std::string mesh;
  uint64_t triangles = 0;
  std::string backend, workload;
  std::string config;  ///< for embree-best and embree-robust-best: the configuration and ray order chosen
  uint64_t rays = 0, hits = 0;
  double build_ms = 0;
  std::vector<std::pair<std::string, double>> build_stages;
  double trace_ms = 0, trace_ms_min = 0, trace_ms_max = 0;  ///< median, min, max over repetitions
  double mrays_per_s = 0;
  double kernel_ms = 0;      ///< median kernel time by the device's clock (CUDA events); 0 on the host
  double end_to_end_ms = 0;  ///< median of the round trip: the rays' conversion or upload, the traversal, the answers back
  std::vector<MemoryUse> memory;
  uint64_t build_peak_bytes = 0;  ///< octree: the build's own peak resident memory above its start; 0: not known
  bool counted = false;  ///< cells_per_ray and tris_per_ray are known
  double cells_per_ray = 0, tris_per_ray = 0;
  double exact_tris_per_ray = 0;  ///< triangles per ray that the float filter left to the double test
  uint64_t disagreements = 0;  ///< rays whose answer differs from the octree's (settled by brute force)
  std::vector<SearchedConfig> searched;  ///< embree-best: every configuration it tried
};

struct BenchMesh {
  std::string name;
  uint64_t triangles = 0, leaves_unbalanced = 0, leaves_2to1 = 0, leaves = 0;  ///< leaves: with octrace's 4:1
};

struct Machine {
  std::string cpu, compiler, date;
  std::string kernels;  ///< the CPU kernels' instruction set (cpu_kernels())
  unsigned cores = 0, threads = 0;
};

Machine this_machine(unsigned threads);
std::string markdown_report(const std::vector<BenchMesh>& meshes, const std::vector<BenchRecord>& records, const Machine& machine);
void write_json(const std::string& path, const std::vector<BenchRecord>& records, const Machine& machine);
void write_bar_chart(const std::string& path, const std::vector<BenchRecord>& records);

}  // namespace octrace::cli
