#include "bench_report.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include "octrace/file_io.h"
#include "render/image.h"
#include "octrace/error.h"
#include "render/text.h"

namespace octrace::cli {

namespace {

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\', out += c;
    else if (static_cast<unsigned char>(c) < 0x20) out += fmt::format("\\u{:04x}", static_cast<int>(c));
    else out += c;
  }
  return out + "\"";
}

std::string json_number(double x) { return std::isfinite(x) ? fmt::format("{:.6g}", x) : "null"; }

uint64_t memory_of(const BenchRecord& r, const std::string& array) {
  for (const auto& m : r.memory)
    if (m.array == array) return m.bytes;
  return 0;
}
uint64_t memory_total(const BenchRecord& r) {
  uint64_t t = 0;
  for (const auto& m : r.memory) t += m.bytes;
  return t;
}

/// Distinct values of a field, in order of first appearance.
template <class F>
std::vector<std::string> distinct(const std::vector<BenchRecord>& records, F field) {
  std::vector<std::string> out;
  for (const auto& r : records)
    if (std::find(out.begin(), out.end(), field(r)) == out.end()) out.push_back(field(r));
  return out;
}

const BenchRecord* find(const std::vector<BenchRecord>& records, const std::string& mesh, const std::string& workload, const std::string& backend) {
  for (const auto& r : records)
    if (r.mesh == mesh && r.workload == workload && r.backend == backend) return &r;
  return nullptr;
}

}  // namespace

Machine this_machine(unsigned threads) {
  Machine m;
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);)
    if (line.rfind("model name", 0) == 0) {
      m.cpu = line.substr(line.find(':') + 2);
      break;
    }
  if (m.cpu.empty()) m.cpu = "unknown CPU";
  m.cores = std::max(1u, std::thread::hardware_concurrency());
  m.threads = threads ? threads : m.cores;
  m.compiler = "g++ " __VERSION__;
  m.kernels = cpu_kernels();
  const std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  m.date = buf;
  return m;
}

std::string markdown_report(const std::vector<BenchMesh>& meshes, const std::vector<BenchRecord>& records, const Machine& machine) {
  std::string md = fmt::format("# octrace bench, {}\n\nMachine: {}, {} cores, {} threads; {}; CPU kernels {}. Every backend's answers "
                               "were checked ray by ray against the octree's before timing.\n\n",
                               machine.date, machine.cpu, machine.cores, machine.threads, machine.compiler, machine.kernels);
  md += "## Table 1: leaves without / with the 2:1 constraint (the paper's), and with octrace's 4:1\n\n"
        "| mesh | triangles | without | with 2:1 | ratio | with 4:1 | ratio |\n|---|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& m : meshes) {
    const double free_leaves = std::max<double>(1.0, static_cast<double>(m.leaves_unbalanced));
    md += fmt::format("| {} | {} | {} | {} | {:.0f}% | {} | {:.0f}% |\n", m.name, m.triangles, m.leaves_unbalanced, m.leaves_2to1,
                      100.0 * static_cast<double>(m.leaves_2to1) / free_leaves, m.leaves, 100.0 * static_cast<double>(m.leaves) / free_leaves);
  }

  const auto backends = distinct(records, [](const BenchRecord& r) { return r.backend; });
  const auto mesh_names = distinct(records, [](const BenchRecord& r) { return r.mesh; });
  const auto workloads = distinct(records, [](const BenchRecord& r) { return r.workload; });
  md += "\n## Table 3: Mrays/s (ms per frame, median), and octree / baseline\n\n| mesh | workload | rays |";
  for (const auto& b : backends) md += " " + b + " |";
  for (size_t k = 1; k < backends.size(); ++k) md += " octree / " + backends[k] + " |";
  const bool best = std::find(backends.begin(), backends.end(), "embree-best") != backends.end();
  if (best) md += " embree-best is |";
  md += "\n|---|---|---:|";
  for (size_t k = 0; k < 2 * backends.size() - 1; ++k) md += "---:|";
  if (best) md += "---|";
  md += "\n";
  for (const auto& m : mesh_names)
    for (const auto& w : workloads) {
      const BenchRecord* oct = find(records, m, w, "octree");
      if (!oct) continue;
      md += fmt::format("| {} | {} | {} |", m, w, oct->rays);
      for (const auto& b : backends) {
        const BenchRecord* r = find(records, m, w, b);
        md += r ? fmt::format(" {:.2f} ({:.1f}) |", r->mrays_per_s, r->trace_ms) : " |";
      }
      for (size_t k = 1; k < backends.size(); ++k) {
        const BenchRecord* r = find(records, m, w, backends[k]);
        md += r && r->mrays_per_s > 0 ? fmt::format(" {:.2f}x |", oct->mrays_per_s / r->mrays_per_s) : " |";
      }
      if (best) {
        const BenchRecord* b = find(records, m, w, "embree-best");
        md += " " + (b ? b->config : std::string()) + " |";
      }
      md += "\n";
    }

  if (best) {
    md += "\nEmbree at its best: every configuration (scene flags, build quality, call) on the rays in rows and in tiles "
          "(Morton order), its answers checked first; the fastest that passed, and the fastest robust one.\n\n"
          "| mesh | workload | embree-best | Mrays/s | embree-robust-best | Mrays/s | passed the check | octree-tiles / embree-best |\n"
          "|---|---|---|---:|---|---:|---:|---:|\n";
    for (const auto& m : mesh_names)
      for (const auto& w : workloads) {
        const BenchRecord* b = find(records, m, w, "embree-best");
        if (!b) continue;
        const BenchRecord* rb = find(records, m, w, "embree-robust-best");
        size_t passed = 0;
        for (const auto& c : b->searched) passed += c.rejected.empty();
        const BenchRecord* tiles = find(records, m, w, "octree-tiles");
        md += fmt::format("| {} | {} | {} | {:.2f} | {} | {} | {} of {} | {} |\n", m, w, b->config, b->mrays_per_s, rb ? rb->config : "none passed",
                          rb ? fmt::format("{:.2f}", rb->mrays_per_s) : "", passed, b->searched.size(),
                          tiles && b->mrays_per_s > 0 ? fmt::format("{:.2f}x", tiles->mrays_per_s / b->mrays_per_s) : "");
      }
  }

  md += "\n## Table 4: memory (MB)\n\n| mesh | cube map | cells (with the boxes and slabs) | triangles | octree total | octree bytes/triangle | locator (derived) | hierarchy (derived) | the build's own peak, and x the whole |";
  for (size_t k = 1; k < backends.size(); ++k) md += " " + backends[k] + " |";
  md += "\n|---|---:|---:|---:|---:|---:|---:|---:|---:|";
  for (size_t k = 1; k < backends.size(); ++k) md += "---:|";
  md += "\n";
  for (const auto& m : mesh_names) {
    const BenchRecord* oct = find(records, m, workloads.front(), "octree");
    if (!oct) continue;
    const uint64_t paper = memory_total(*oct) - memory_of(*oct, "locator") - memory_of(*oct, "hierarchy");
    md += fmt::format("| {} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.1f} | {:.2f} | {:.2f} |", m, memory_of(*oct, "cube_map") / 1e6,
                      memory_of(*oct, "cells") / 1e6, memory_of(*oct, "triangles") / 1e6, paper / 1e6,
                      static_cast<double>(paper) / std::max<uint64_t>(1, oct->triangles), memory_of(*oct, "locator") / 1e6,
                      memory_of(*oct, "hierarchy") / 1e6);
    // Issue 13's measure: the peak resident memory the build raised, against everything it made.
    if (!oct->build_peak_bytes)
      md += " |";
    else if (const double ratio = build_peak_ratio(oct->build_peak_bytes, memory_total(*oct)))
      md += fmt::format(" {:.2f} ({:.2f}x) |", oct->build_peak_bytes / 1e6, ratio);
    else
      md += fmt::format(" {:.2f} (no ratio: a structure under 1 MiB) |", oct->build_peak_bytes / 1e6);
    for (size_t k = 1; k < backends.size(); ++k) {
      const BenchRecord* r = find(records, m, workloads.front(), backends[k]);
      md += r ? fmt::format(" {:.2f} |", memory_total(*r) / 1e6) : " |";
    }
    md += "\n";
  }

  md += "\n## Build time (ms)\n\n| mesh | backend | total | stages |\n|---|---|---:|---|\n";
  for (const auto& m : mesh_names)
    for (const auto& b : backends) {
      const BenchRecord* r = find(records, m, workloads.front(), b);
      if (!r) continue;
      std::string stages;
      for (const auto& [name, ms] : r->build_stages) stages += fmt::format("{} {:.0f}, ", name, ms);
      if (!stages.empty()) stages.resize(stages.size() - 2);
      md += fmt::format("| {} | {} | {:.0f} | {} |\n", m, b, r->build_ms, stages);
    }

  md += "\n## Work per ray (octree: leaves visited; bvh: nodes visited; triangles tested, and of them decided by the exact double test: "
        "those the float filter could not rule out)\n\n| mesh | workload | octree leaves | octree triangles | of them exact | bvh nodes | bvh triangles | of them exact |\n"
        "|---|---|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& m : mesh_names)
    for (const auto& w : workloads) {
      const BenchRecord* o = find(records, m, w, "octree");
      const BenchRecord* b = find(records, m, w, "bvh");
      if (!o) continue;
      auto counted = [&](double x) { return b && b->counted ? fmt::format("{:.2f}", x) : std::string(); };
      md += fmt::format("| {} | {} | {:.2f} | {:.2f} | {:.2f} | {} | {} | {} |\n", m, w, o->cells_per_ray, o->tris_per_ray, o->exact_tris_per_ray,
                        counted(b ? b->cells_per_ray : 0), counted(b ? b->tris_per_ray : 0), counted(b ? b->exact_tris_per_ray : 0));
    }

  md += "\n## Agreement with the octree\n\nbvh must agree bit for bit. Embree's float32 test may round the other way on rays through "
        "edges; each such ray was settled by a double-precision brute force, which agreed with the octree.\n\n| mesh | workload |";
  for (size_t k = 1; k < backends.size(); ++k) md += " " + backends[k] + " |";
  md += "\n|---|---|";
  for (size_t k = 1; k < backends.size(); ++k) md += "---:|";
  md += "\n";
  for (const auto& m : mesh_names)
    for (const auto& w : workloads) {
      md += fmt::format("| {} | {} |", m, w);
      for (size_t k = 1; k < backends.size(); ++k) {
        const BenchRecord* r = find(records, m, w, backends[k]);
        md += r ? fmt::format(" {} |", r->disagreements) : " |";
      }
      md += "\n";
    }
  return md;
}

void write_json(const std::string& path, const std::vector<BenchRecord>& records, const Machine& machine) {
  const std::string machine_json =
      fmt::format(R"({{"cpu": {}, "cores": {}, "threads": {}, "compiler": {}, "kernels": {}, "date": {}}})", json_string(machine.cpu), machine.cores,
                  machine.threads, json_string(machine.compiler), json_string(machine.kernels), json_string(machine.date));
  std::string out = "[\n";
  for (size_t i = 0; i < records.size(); ++i) {
    const BenchRecord& r = records[i];
    std::string stages, memory, searched;
    for (const auto& c : r.searched)
      searched += fmt::format(R"({}{{"config": {}, "trace_ms": {}, "disagreements": {}, "rejected": {}}})", searched.empty() ? "" : ", ",
                              json_string(c.label), c.rejected.empty() ? json_number(c.trace_ms) : "null", c.disagreements,
                              c.rejected.empty() ? "null" : json_string(c.rejected));
    for (const auto& [name, ms] : r.build_stages) stages += fmt::format("{}{}: {}", stages.empty() ? "" : ", ", json_string(name), json_number(ms));
    for (const auto& m : r.memory) memory += fmt::format("{}{}: {}", memory.empty() ? "" : ", ", json_string(m.array), m.bytes);
    out += fmt::format(
        R"(  {{"mesh": {}, "triangles": {}, "backend": {}, "workload": {}, "rays": {}, "hits": {}, "build_ms": {}, "build_stages_ms": {{{}}}, )"
        R"("trace_ms": {}, "trace_ms_min": {}, "trace_ms_max": {}, "mrays_per_s": {}, "kernel_ms": {}, "end_to_end_ms": {}, )"
        R"("memory_bytes": {{{}}}, "memory_total_bytes": {}, "build_peak_bytes": {}, )"
        R"("cells_per_ray": {}, "tris_per_ray": {}, "exact_tris_per_ray": {}, "disagreements": {}, "config": {}, "searched": [{}], "machine": {}}}{})",
        json_string(r.mesh), r.triangles, json_string(r.backend), json_string(r.workload), r.rays, r.hits, json_number(r.build_ms), stages,
        json_number(r.trace_ms), json_number(r.trace_ms_min), json_number(r.trace_ms_max), json_number(r.mrays_per_s),
        r.kernel_ms > 0 ? json_number(r.kernel_ms) : "null", json_number(r.end_to_end_ms), memory, memory_total(r),
        r.build_peak_bytes ? std::to_string(r.build_peak_bytes) : "null",
        r.counted ? json_number(r.cells_per_ray) : "null", r.counted ? json_number(r.tris_per_ray) : "null",
        r.counted ? json_number(r.exact_tris_per_ray) : "null", r.disagreements,
        r.config.empty() ? "null" : json_string(r.config), searched, machine_json,
        i + 1 < records.size() ? ",\n" : "\n");
  }
  out += "]\n";
  io::write_file_atomic(path, out);
}

}  // namespace octrace::cli

namespace octrace::cli {

void write_bar_chart(const std::string& path, const std::vector<BenchRecord>& records) {
  const auto backends = distinct(records, [](const BenchRecord& r) { return r.backend; });
  std::vector<std::pair<std::string, std::string>> groups;  // (mesh, workload)
  for (const auto& r : records)
    if (std::find(groups.begin(), groups.end(), std::make_pair(r.mesh, r.workload)) == groups.end()) groups.push_back({r.mesh, r.workload});
  double top = 0;
  for (const auto& r : records) top = std::max(top, r.mrays_per_s);
  // A round axis maximum: 1, 2 or 5 times a power of ten, at least the tallest bar.
  double step = std::pow(10.0, std::floor(std::log10(std::max(top, 1e-3))));
  while (top / step > 5) step *= 2;
  const double axis = std::ceil(top / step) * step;

  const int bar = 14, gap = 22, left = 90, right = 30, top_margin = 70, bottom = 150;
  const int group_w = static_cast<int>(backends.size()) * bar + gap;
  const int width = std::max(700, left + right + static_cast<int>(groups.size()) * group_w), height = 560;
  io::Image img(static_cast<uint32_t>(width), height);
  fill_rect(img, 0, 0, width, height, 1, 1, 1);
  const int plot_h = height - top_margin - bottom, base = height - bottom;
  static const float palette[6][3] = {{0.85f, 0.33f, 0.10f}, {0.00f, 0.45f, 0.70f}, {0.35f, 0.65f, 0.20f},
                                      {0.55f, 0.35f, 0.65f}, {0.90f, 0.65f, 0.00f}, {0.40f, 0.40f, 0.40f}};
  draw_text(img, left, 16, "mrays/s per backend and workload (median)", 2, 0.1f, 0.1f, 0.1f);
  for (double v = 0; v <= axis + 1e-9; v += step) {  // grid and labels
    const int y = base - static_cast<int>(v / axis * plot_h);
    fill_rect(img, left - 4, y, width - right, y + 1, 0.85f, 0.85f, 0.85f);
    const std::string label = fmt::format("{:g}", v);
    draw_text(img, left - 10 - text_width(label, 2), y - 7, label, 2, 0.3f, 0.3f, 0.3f);
  }
  for (size_t g = 0; g < groups.size(); ++g) {
    const int x0 = left + gap / 2 + static_cast<int>(g) * group_w;
    for (size_t k = 0; k < backends.size(); ++k) {
      const BenchRecord* r = find(records, groups[g].first, groups[g].second, backends[k]);
      if (!r) continue;
      const int h = static_cast<int>(r->mrays_per_s / axis * plot_h);
      const float* c = palette[k % 6];
      fill_rect(img, x0 + static_cast<int>(k) * bar, base - h, x0 + static_cast<int>(k + 1) * bar - 2, base, c[0], c[1], c[2]);
    }
    // The label: the mesh's name without its extension, as wide as the group at most; a name
    // with a space goes on two lines ("built-in" / "351k"). substr, not resize: GCC 12 warns
    // falsely on resize here (-Wrestrict).
    std::string mesh = groups[g].first;
    for (const char* ext : {"_le.ply", ".ply.gz", ".ply", ".obj"}) {
      const size_t n = std::strlen(ext);
      if (mesh.size() > n && mesh.compare(mesh.size() - n, n, ext) == 0) {
        mesh = mesh.substr(0, mesh.size() - n);
        break;
      }
    }
    const size_t space = mesh.find(' ');
    std::string second = space == std::string::npos ? "" : mesh.substr(space + 1);
    if (space != std::string::npos) mesh = mesh.substr(0, space);
    auto fit = [&](std::string text) {
      while (!text.empty() && text_width(text, 1) > group_w - 8) text = text.substr(0, text.size() - 1);
      return text;
    };
    draw_text(img, x0, base + 10, groups[g].second, 1, 0.1f, 0.1f, 0.1f);
    draw_text(img, x0, base + 22, fit(mesh), 1, 0.4f, 0.4f, 0.4f);
    draw_text(img, x0, base + 34, fit(second), 1, 0.4f, 0.4f, 0.4f);
  }
  int lx = left;
  for (size_t k = 0; k < backends.size(); ++k) {  // legend
    const float* c = palette[k % 6];
    fill_rect(img, lx, height - 60, lx + 16, height - 44, c[0], c[1], c[2]);
    draw_text(img, lx + 22, height - 59, backends[k], 2, 0.1f, 0.1f, 0.1f);
    lx += 40 + text_width(backends[k], 2);
  }
  io::write_image(path, img);
}

}  // namespace octrace::cli
