// The command line as a user meets it: help, exit codes, messages that name the file, the
// .npy trace interface, no overwritten inputs, no partial outputs.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "cli_run.h"
#include "helpers.h"
#include "octrace/file_io.h"
#include "octrace/npy.h"

namespace octrace::test {
namespace {

TEST(Cli, HelpEverywhere) {
  for (const char* sub : {"", "build", "render", "trace", "info", "scene"}) {
    const CliResult r = run(std::string(sub) + " --help");
    EXPECT_EQ(r.code, 0) << sub;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << r.out;
  }
  EXPECT_NE(run("--help").out.find("Exit codes"), std::string::npos);
}

TEST(Cli, BadCommandLineExits2AndBadInputExits1) {
  EXPECT_EQ(run("render --width nonsense").code, 2);
  EXPECT_EQ(run("frobnicate").code, 2);
  const CliResult missing = run("info " + tmp("nothing.ply"));
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.out.find(tmp("nothing.ply")), std::string::npos) << missing.out;
  std::ofstream(tmp("broken.ply")) << "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n";
  const CliResult broken = run("info " + tmp("broken.ply"));
  EXPECT_EQ(broken.code, 1);
  EXPECT_NE(broken.out.find("end_header"), std::string::npos) << broken.out;
}

TEST(Cli, TraceWritesTheSameHitsAsTheLibrary) {
  ASSERT_EQ(run("scene --triangles 10000 -o " + tmp("blob.ply")).code, 0);
  const Mesh mesh = load_mesh(tmp("blob.ply"));
  const auto rays = random_rays(mesh, 5000, 3);
  io::write_rays_npy(tmp("rays.npy"), rays);
  ASSERT_EQ(run("build " + tmp("blob.ply") + " -o " + tmp("blob.oct")).code, 0);
  for (const std::string& scene : {tmp("blob.ply"), tmp("blob.oct")}) {
    std::filesystem::remove(tmp("hits.npy"));
    const CliResult r = run("trace " + scene + " --rays " + tmp("rays.npy") + " --out " + tmp("hits.npy"));
    ASSERT_EQ(r.code, 0) << r.out;
    const std::string bytes = io::read_file_bytes(tmp("hits.npy"));
    ASSERT_GE(bytes.size(), rays.size() * sizeof(Hit));
    std::vector<Hit> hits(rays.size());
    std::memcpy(hits.data(), bytes.data() + bytes.size() - hits.size() * sizeof(Hit), hits.size() * sizeof(Hit));
    const auto tris = triangles_of(mesh);
    for (size_t i = 0; i < rays.size(); ++i) {
      const Hit ref = trace_brute_force(tris.data(), static_cast<uint32_t>(tris.size()), rays[i]);
      ASSERT_EQ(hits[i].prim, ref.prim) << "ray " << i;
      if (ref.hit()) {
        ASSERT_EQ(hits[i].t, ref.t) << "ray " << i;
      }
    }
  }
}

/// A .npy file of one int32 (or int64) per entry, as NumPy writes it.
template <class Int>
void write_ints_npy(const std::string& path, const std::vector<Int>& values) {
  std::string dict = std::string("{'descr': '<i") + (sizeof(Int) == 8 ? "8" : "4") + "', 'fortran_order': False, 'shape': (" + std::to_string(values.size()) + ",), }";
  dict.append((64 - (10 + dict.size() + 1) % 64) % 64, ' ');
  dict += '\n';
  std::string bytes("\x93NUMPY\x01\x00", 8);
  bytes.push_back(static_cast<char>(dict.size() & 0xFF));
  bytes.push_back(static_cast<char>(dict.size() >> 8));
  bytes += dict;
  bytes.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(Int));
  io::write_file_atomic(path, bytes);
}

// OCTRACE_ISA picks the kernels of one instruction set among those this CPU runs
// (src/cpu/kernels.h); each gives the same bytes. One it cannot run is refused, naming them.
TEST(Cli, EveryInstructionSetTracesTheSameHits) {
  ASSERT_EQ(run("scene --triangles 20000 -o " + tmp("isa_blob.ply")).code, 0);
  const Mesh mesh = load_mesh(tmp("isa_blob.ply"));
  io::write_rays_npy(tmp("isa_rays.npy"), random_rays(mesh, 20000, 71));
  const std::vector<std::string> sets = runnable_cpu_kernels();
  ASSERT_FALSE(sets.empty());
  std::string first;
  for (const std::string& set : sets) {
    for (const char* backend : {"octree", "bvh"}) {
      std::filesystem::remove(tmp("isa_hits.npy"));
      const CliResult r = run("trace " + tmp("isa_blob.ply") + " --backend " + backend + " --rays " + tmp("isa_rays.npy") + " --out " +
                                  tmp("isa_hits.npy"),
                              "OCTRACE_ISA=" + set);
      ASSERT_EQ(r.code, 0) << set << ": " << r.out;
      const std::string bytes = io::read_file_bytes(tmp("isa_hits.npy"));
      if (first.empty()) first = bytes;
      EXPECT_EQ(bytes, first) << set << ", " << backend << ": other hits than " << sets.front() << "'s octree";
    }
    const CliResult info = run("info " + tmp("isa_blob.ply"), "OCTRACE_ISA=" + set);
    EXPECT_NE(info.out.find("CPU kernels:          " + set + " "), std::string::npos) << info.out;
  }
  const CliResult plain = run("info " + tmp("isa_blob.ply"));
  EXPECT_NE(plain.out.find("CPU kernels:          " + sets.front() + " "), std::string::npos) << "the widest by default: " << plain.out;
  for (const std::string bad : {"pentium", "avx512", "avx2"}) {
    if (std::find(sets.begin(), sets.end(), bad) != sets.end()) continue;  // this CPU runs it
    const CliResult r = run("trace " + tmp("isa_blob.ply") + " --rays " + tmp("isa_rays.npy") + " --out " + tmp("never.npy"), "OCTRACE_ISA=" + bad);
    EXPECT_EQ(r.code, 1) << bad << ": " << r.out;
    EXPECT_NE(r.out.find("OCTRACE_ISA=" + bad + ": not a set of kernels"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("it runs: " + sets.front()), std::string::npos) << r.out;
  }
}

// One binary for every x86-64: on a CPU without AVX (QEMU's Nehalem, when qemu-user is
// installed) the program runs the baseline kernels and the build's baseline clones
// (src/cpu/clones.h), and answers as on this machine, byte for byte.
TEST(Cli, RunsTheSameOnAnX86_64WithoutAvx) {
#if !defined(__x86_64__)
  GTEST_SKIP() << "not an x86-64 build";
#endif
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "an AddressSanitizer build does not run under qemu-user (its shadow memory); the release build runs this test";
#endif
  if (std::system("command -v qemu-x86_64 >/dev/null 2>&1") != 0) GTEST_SKIP() << "qemu-x86_64 not installed (apt-get install qemu-user)";
  const std::string old_cpu = "qemu-x86_64 -cpu Nehalem";
  const CliResult info = run("info builtin --triangles 10000", old_cpu);
  ASSERT_EQ(info.code, 0) << info.out;
  EXPECT_NE(info.out.find("CPU kernels:          x86-64 (this CPU runs: x86-64;"), std::string::npos) << info.out;
  ASSERT_EQ(run("scene --triangles 10000 -o " + tmp("old_cpu.ply")).code, 0);
  const Mesh mesh = load_mesh(tmp("old_cpu.ply"));
  io::write_rays_npy(tmp("old_cpu_rays.npy"), random_rays(mesh, 5000, 72));
  for (const char* backend : {"octree", "bvh"}) {
    std::string hits[2];
    for (int emulated = 0; emulated < 2; ++emulated) {
      // Built there and traced there: the clones of the build and the kernels of the trace.
      std::filesystem::remove(tmp("old_cpu_hits.npy"));
      const CliResult r = run(std::string("trace ") + tmp("old_cpu.ply") + " --backend " + backend + " --rays " + tmp("old_cpu_rays.npy") +
                                  " --out " + tmp("old_cpu_hits.npy"),
                              emulated ? old_cpu : "");
      ASSERT_EQ(r.code, 0) << backend << (emulated ? " on Nehalem: " : ": ") << r.out;
      hits[emulated] = io::read_file_bytes(tmp("old_cpu_hits.npy"));
    }
    EXPECT_EQ(hits[0], hits[1]) << backend << ": other hits on a CPU without AVX";
  }
}

TEST(Cli, TraceSkipsTheTriangleEachRayNames) {
  ASSERT_EQ(run("scene --triangles 10000 -o " + tmp("skip_blob.ply")).code, 0);
  const Mesh mesh = load_mesh(tmp("skip_blob.ply"));
  // Rays leaving points of the triangles at tmin = 0, each skipping its own (some none).
  std::vector<Ray> rays;
  std::vector<int32_t> skip;
  for (uint32_t i = 0; i < 3000; ++i) {
    const uint32_t p = (i * 2654435761u) % static_cast<uint32_t>(mesh.triangle_count());
    const Triangle t = mesh.triangle(p);
    const Vec3 o = (t.v0 + t.v1 + t.v2) * (1.0f / 3.0f);
    const Vec3 d{std::sin(1.0f * i), std::cos(1.7f * i), std::sin(2.3f * i + 1.0f)};
    rays.push_back({o, 0.0f, d, kInf});
    skip.push_back(i % 10 == 0 ? -1 : static_cast<int32_t>(p));
  }
  io::write_rays_npy(tmp("skip_rays.npy"), rays);
  write_ints_npy(tmp("skip.npy"), skip);
  std::vector<int64_t> wide(skip.begin(), skip.end());
  write_ints_npy(tmp("skip64.npy"), wide);
  const auto tris = triangles_of(mesh);
  for (const char* file : {"skip.npy", "skip64.npy"}) {
    std::filesystem::remove(tmp("skip_hits.npy"));
    const CliResult r = run("trace " + tmp("skip_blob.ply") + " --rays " + tmp("skip_rays.npy") + " --skip " + tmp(file) + " --out " + tmp("skip_hits.npy"));
    ASSERT_EQ(r.code, 0) << r.out;
    const std::string bytes = io::read_file_bytes(tmp("skip_hits.npy"));
    std::vector<Hit> hits(rays.size());
    std::memcpy(hits.data(), bytes.data() + bytes.size() - hits.size() * sizeof(Hit), hits.size() * sizeof(Hit));
    size_t own = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      const Hit ref = trace_brute_force(tris.data(), static_cast<uint32_t>(tris.size()), rays[i], skip[i]);
      ASSERT_EQ(hits[i].prim, ref.prim) << file << " ray " << i;
      ASSERT_TRUE(!ref.hit() || hits[i].t == ref.t) << file << " ray " << i;
      own += skip[i] >= 0 && hits[i].prim == skip[i];
    }
    EXPECT_EQ(own, 0u) << file;
  }
  // A skip file that does not fit the rays is refused with the file and the entry named.
  auto refused = [&](const std::string& file, const std::string& says) {
    const CliResult r = run("trace " + tmp("skip_blob.ply") + " --rays " + tmp("skip_rays.npy") + " --skip " + tmp(file) + " --out " + tmp("never.npy"));
    EXPECT_EQ(r.code, 1) << file;
    EXPECT_NE(r.out.find(tmp(file)), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(says), std::string::npos) << r.out;
  };
  write_ints_npy(tmp("skip_short.npy"), std::vector<int32_t>(10, -1));
  refused("skip_short.npy", "needs shape (3000,)");
  std::vector<int32_t> beyond = skip;
  beyond[17] = static_cast<int32_t>(mesh.triangle_count());
  write_ints_npy(tmp("skip_beyond.npy"), beyond);
  refused("skip_beyond.npy", "entry 17");
  io::write_rays_npy(tmp("skip_floats.npy"), rays);
  refused("skip_floats.npy", "int32 or int64");
  EXPECT_FALSE(std::filesystem::exists(tmp("never.npy")));
}

TEST(Cli, RefusesToOverwriteInputsAndLeavesNoPartialOutput) {
  ASSERT_EQ(run("scene --triangles 10000 -o " + tmp("in.ply")).code, 0);
  const auto size = std::filesystem::file_size(tmp("in.ply"));
  EXPECT_EQ(run("render " + tmp("in.ply") + " -o " + tmp("in.ply")).code, 1);
  EXPECT_EQ(std::filesystem::file_size(tmp("in.ply")), size);
  std::ofstream(tmp("bad_rays.npy")) << "garbage";
  std::filesystem::remove(tmp("never.npy"));
  EXPECT_EQ(run("trace " + tmp("in.ply") + " --rays " + tmp("bad_rays.npy") + " --out " + tmp("never.npy")).code, 1);
  EXPECT_FALSE(std::filesystem::exists(tmp("never.npy")));
}

TEST(Cli, RenderAndInfoReport) {
  const CliResult r = run("render builtin --triangles 10000 --width 64 --height 48 --repeat 1 -o " + tmp("img.png"));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("Mrays/s"), std::string::npos);
  EXPECT_GT(std::filesystem::file_size(tmp("img.png")), 100u);
  const CliResult heat = run("render builtin --triangles 10000 --width 64 --height 48 --shade cells -o " + tmp("heat.png"));
  ASSERT_EQ(heat.code, 0) << heat.out;
  EXPECT_NE(heat.out.find("leaves visited per ray"), std::string::npos) << heat.out;
  const CliResult info = run("info builtin --triangles 20000");  // a structure over 1 MiB: the peak's ratio is given
  ASSERT_EQ(info.code, 0) << info.out;
  for (const char* field : {"leaves:", "leaves per depth", "triangles per leaf", "neighbors per leaf", "references/triangle", "memory (MB)", "build time", "peak memory (MiB)"})
    EXPECT_NE(info.out.find(field), std::string::npos) << field;
  // The build's own peak against the structure (issue 13's measure), in a fresh process: the
  // structure is all written, so resident, at the build's end.
  const size_t own = info.out.find("x the structure");
  if (own != std::string::npos) {  // where /proc/self/status exists
    const size_t from = info.out.rfind(", ", own);
    ASSERT_NE(from, std::string::npos) << info.out;
    EXPECT_GE(std::stod(info.out.substr(from + 2, own - from - 2)), 1.0) << info.out;
  }
  // Under 1 MiB of structure the resident counts' pages are most of the peak: no ratio (a
  // two-triangle mesh's was 1690x).
  std::ofstream(tmp("two.obj")) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n";
  const CliResult tiny = run("info " + tmp("two.obj"));
  ASSERT_EQ(tiny.code, 0) << tiny.out;
  EXPECT_EQ(tiny.out.find("x the structure"), std::string::npos) << tiny.out;
  if (tiny.out.find("own peak") != std::string::npos) {  // where /proc/self/status exists
    EXPECT_NE(tiny.out.find("no ratio"), std::string::npos) << tiny.out;
  }
  const CliResult table1 = run("build builtin --triangles 10000 --no-balance");
  ASSERT_EQ(table1.code, 0) << table1.out;
  for (const char* field : {"leaves without balance", "leaves with 2:1 (paper)", "leaves with 4:1"})
    EXPECT_NE(table1.out.find(field), std::string::npos) << table1.out;
}

}  // namespace
}  // namespace octrace::test

namespace octrace::test {
namespace {

TEST(Cli, BenchChecksAnswersAndWritesTheRecords) {
  std::filesystem::remove(tmp("blob_bench.ply"));
  const CliResult r = run("bench --width 64 --height 64 --repeat 1 --backends octree,bvh --workloads primary,shadow,ao,diffuse --json " +
                          tmp("bench.json") + " --plot " + tmp("bench.png") + " " + tmp("blob_bench.ply"));
  // The mesh does not exist yet: a clear error, exit 1.
  EXPECT_EQ(r.code, 1);
  ASSERT_EQ(run("scene --triangles 10000 -o " + tmp("blob_bench.ply")).code, 0);
  const CliResult ok = run("bench --width 64 --height 64 --repeat 1 --backends octree,bvh --workloads primary,shadow,ao,diffuse,random --json " +
                           tmp("bench.json") + " --plot " + tmp("bench.png") + " " + tmp("blob_bench.ply"));
  ASSERT_EQ(ok.code, 0) << ok.out;
  for (const char* table : {"Table 1", "Table 3", "Table 4", "Build time", "Work per ray", "Agreement"})
    EXPECT_NE(ok.out.find(table), std::string::npos) << table;
  const std::string json = io::read_file_bytes(tmp("bench.json"));
  for (const char* key : {"\"mesh\"", "\"triangles\"", "\"backend\"", "\"workload\"", "\"rays\"", "\"build_ms\"", "\"trace_ms\"",
                          "\"mrays_per_s\"", "\"memory_bytes\"", "\"cells_per_ray\"", "\"tris_per_ray\"", "\"exact_tris_per_ray\"", "\"machine\"",
                          "\"random\""})
    EXPECT_NE(json.find(key), std::string::npos) << key;
  size_t records = 0;
  for (size_t p = json.find("\"backend\""); p != std::string::npos; p = json.find("\"backend\"", p + 1)) ++records;
  EXPECT_EQ(records, 15u);  // (octree on rows, octree on tiles, bvh) x 5 workloads
  // The octree's build peak is measured (issue 13: at most 2x the structure; only reported) on
  // Linux, where the process's earlier peak can be reset; the BVH has none.
  const std::regex peak(R"rx("backend": "octree",[^\n]*"memory_total_bytes": ([0-9]+), "build_peak_bytes": ([0-9]+|null))rx");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(json, m, peak));
#if defined(__linux__)
  ASSERT_NE(m[2].str(), "null");
  EXPECT_GT(std::stoull(m[2].str()), std::stoull(m[1].str()) / 4);  // at least the records and blocks it wrote
#endif
  EXPECT_NE(json.find(R"("backend": "bvh")"), std::string::npos);
  const std::regex bvh_peak(R"rx("backend": "bvh",[^\n]*"build_peak_bytes": null)rx");
  EXPECT_TRUE(std::regex_search(json, bvh_peak));
  EXPECT_GT(std::filesystem::file_size(tmp("bench.png")), 1000u);
  EXPECT_EQ(run("bench --backends octree,kdtree " + tmp("blob_bench.ply")).code, 1);
}

TEST(Cli, RenderTakesAnEmbreeConfiguration) {
  if (!backend_available(Backend::Embree)) GTEST_SKIP() << "built without Embree";
  const std::string out = tmp("embree_np.png");
  const CliResult r = run("render builtin --triangles 10000 --width 96 --height 64 --repeat 1 --backend embree-default-high-Npx1024-coherent -o " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("backend embree-default-high-Npx1024-coherent"), std::string::npos) << r.out;
  // The octree's hits, up to Embree's float rounding on a ray through an edge.
  const CliResult o = run("render builtin --triangles 10000 --width 96 --height 64 --repeat 1 -o " + tmp("octree_np.png"));
  ASSERT_EQ(o.code, 0) << o.out;
  auto hits = [](const std::string& text) { return std::stol(text.substr(text.find(" rays, ") + 7)); };
  EXPECT_LE(std::labs(hits(r.out) - hits(o.out)), 2) << r.out << o.out;
  EXPECT_GT(hits(o.out), 100);
  const CliResult bad = run("render builtin --triangles 10000 --backend embree-robust-high-1M -o " + out);
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.out.find("unknown backend 'embree-robust-high-1M'"), std::string::npos) << bad.out;
}

TEST(Cli, BenchMeasuresEmbreeAtItsBest) {
  if (!backend_available(Backend::Embree)) GTEST_SKIP() << "built without Embree";
  ASSERT_EQ(run("scene --triangles 10000 -o " + tmp("blob_best.ply")).code, 0);
  const CliResult r = run("bench --width 64 --height 64 --repeat 1 --search-repeat 1 --backends octree,embree-best,embree-default-medium-1Mx1024-coherent "
                          "--workloads primary,shadow --json " + tmp("best.json") + " " + tmp("blob_best.ply"));
  ASSERT_EQ(r.code, 0) << r.out;
  // Table 3's first ratio is against Embree's best, the robust best beside it; the chosen
  // configurations are named.
  EXPECT_NE(r.out.find("| octree / embree-best | octree / embree-robust-best | octree / octree-tiles | octree / embree-default-medium-1Mx1024-coherent |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Embree at its best"), std::string::npos);
  EXPECT_NE(r.out.find("of 192 |"), std::string::npos);  // 96 configurations x 2 ray orders, checked
  const std::string json = io::read_file_bytes(tmp("best.json"));
  size_t records = 0, searched = 0;
  for (size_t p = json.find("\"backend\""); p != std::string::npos; p = json.find("\"backend\"", p + 1)) ++records;
  for (size_t p = json.find("\"rejected\""); p != std::string::npos; p = json.find("\"rejected\"", p + 1)) ++searched;
  EXPECT_EQ(records, 10u);  // (octree on rows and on tiles, embree-best, embree-robust-best, one named configuration) x 2 workloads
  EXPECT_EQ(searched, 384u);  // every configuration and order, on both workloads, on embree-best's records
  EXPECT_NE(json.find("\"config\": \"embree-"), std::string::npos);
  EXPECT_EQ(run("bench --backends octree,embree-robust-high-8-coherent " + tmp("blob_best.ply")).code, 1);
}

}  // namespace
}  // namespace octrace::test
