// Wrong inputs fail loudly (exit 1 for bad input, 2 for a bad command line, a message naming
// the thing), and early: before a long build, not after it.
#include <fmt/core.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "cli_run.h"
#include "helpers.h"
#include "octrace/file_io.h"
#include "octrace/npy.h"

namespace octrace::test {
namespace {

bool has(const CliResult& r, const std::string& text) { return r.out.find(text) != std::string::npos; }

/// A small mesh file for the commands below, written once.
std::string blob() {
  const std::string path = tmp("input_blob.ply");
  if (!std::filesystem::exists(path)) save_ply(make_procedural_scene({10000, 4}), path);
  return path;
}

TEST(CliInput, TheBuiltInSceneMustBeNamed) {
  io::write_rays_npy(tmp("some_rays.npy"), std::vector<Ray>(10));
  const CliResult forgot = run("trace --rays " + tmp("some_rays.npy") + " --out " + tmp("some_hits.npy"));
  EXPECT_EQ(forgot.code, 2) << forgot.out;
  EXPECT_TRUE(has(forgot, "builtin")) << forgot.out;
  EXPECT_FALSE(std::filesystem::exists(tmp("some_hits.npy")));
  for (const char* cmd : {"render -o x.png", "info", "build -o x.oct"}) EXPECT_EQ(run(cmd).code, 2) << cmd;
  const CliResult sized = run("info " + blob() + " --triangles 20000");
  EXPECT_EQ(sized.code, 2) << sized.out;
  EXPECT_TRUE(has(sized, "built-in")) << sized.out;
  EXPECT_EQ(run("info builtin --triangles 10000").code, 0);
}

TEST(CliInput, OutOfRangeOptionsAreCommandLineErrors) {
  for (const std::string& args : std::vector<std::string>{"info builtin --max-depth 25", "info builtin --triangles 5", "scene --triangles 5 -o " + tmp("s.ply"),
                                                         "info builtin --map-level 13", "bench --max-depth 21 " + blob()}) {
    const CliResult r = run(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.out;
  }
  const CliResult embree = run("build " + blob() + " --backend embree -o " + tmp("e.oct"));
  EXPECT_EQ(embree.code, 2) << embree.out;
  EXPECT_TRUE(has(embree, "--backend")) << embree.out;
}

TEST(CliInput, MeshesAreWrittenAsTheirNameSaysAndEmptyOnesRefused) {
  ASSERT_EQ(run("scene --triangles 10000 -o " + tmp("s.obj")).code, 0);
  EXPECT_EQ(io::read_file_bytes(tmp("s.obj")).substr(0, 1), "#");
  const CliResult info = run("info " + tmp("s.obj"));
  ASSERT_EQ(info.code, 0) << info.out;
  EXPECT_TRUE(has(info, "triangles")) << info.out;
  EXPECT_EQ(load_mesh(tmp("s.obj")).triangle_count(), make_procedural_scene({10000, 1}).triangle_count());
  const CliResult stl = run("scene --triangles 10000 -o " + tmp("s.xyz"));
  EXPECT_EQ(stl.code, 1) << stl.out;
  EXPECT_TRUE(has(stl, ".ply or .obj")) << stl.out;
  std::ofstream(tmp("garbage.obj")) << "this is\nnot a mesh\n";
  const CliResult garbage = run("info " + tmp("garbage.obj"));
  EXPECT_EQ(garbage.code, 1) << garbage.out;
  EXPECT_TRUE(has(garbage, tmp("garbage.obj") + ": no triangles")) << garbage.out;
  std::ofstream(tmp("bad_index.obj")) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 7\n";
  const CliResult index = run("info " + tmp("bad_index.obj"));
  EXPECT_EQ(index.code, 1);
  EXPECT_TRUE(has(index, "line 5: the face uses vertex 7, but the file has 3")) << index.out;
}

TEST(CliInput, ImagesAreWrittenAsTheirNameSaysOrRefusedFirst) {
  const std::string small = " --width 32 --height 24 --repeat 1 ";
  const CliResult exr = run("render " + blob() + small + "-o " + tmp("out.exr"));
  EXPECT_EQ(exr.code, 1) << exr.out;
  EXPECT_TRUE(has(exr, "cannot write images as '.exr'")) << exr.out;
  EXPECT_FALSE(has(exr, "reading")) << "refused after reading the mesh:\n" << exr.out;
  const std::pair<const char*, std::string> formats[] = {{"out.jpg", "\xFF\xD8"}, {"out.png", "\x89PNG"}, {"out.bmp", "BM"}, {"out.hdr", "#?RADIANCE"}};
  for (const auto& [name, magic] : formats) {
    const CliResult r = run("render " + blob() + small + "-o " + tmp(name));
    ASSERT_EQ(r.code, 0) << name << ": " << r.out;
    EXPECT_EQ(io::read_file_bytes(tmp(name)).substr(0, magic.size()), magic) << name;
  }
}

TEST(CliInput, UnwritableOutputsAreReportedBeforeTheBuild) {
  const std::string nowhere = ::testing::TempDir() + "no_such_folder/out";
  for (const std::string& args : {"render " + blob() + " -o " + nowhere + ".png", "build " + blob() + " -o " + nowhere + ".oct",
                                 "scene -o " + nowhere + ".ply", "bench " + blob() + " --json " + nowhere + ".json"}) {
    const CliResult r = run(args);
    EXPECT_EQ(r.code, 1) << args << ": " << r.out;
    EXPECT_TRUE(has(r, "does not exist")) << r.out;
    EXPECT_FALSE(has(r, "building")) << "refused after the build:\n" << r.out;
  }
}

TEST(CliInput, CameraErrorsComeFirstAndATopDownViewWorks) {
  const std::string small = " --width 32 --height 24 --repeat 1 -o " + tmp("cam.png");
  const CliResult same = run("render " + blob() + small + " --eye 1 2 3 --target 1 2 3");
  EXPECT_EQ(same.code, 2) << same.out;
  EXPECT_TRUE(has(same, "no view direction")) << same.out;
  const Mesh mesh = load_mesh(blob());
  Vec3 lo, hi;
  mesh.bounds(lo, hi);
  const Vec3 c = (lo + hi) * 0.5f;
  // Straight down the default up vector (+y).
  const CliResult down = run(fmt::format("render {}{} --eye {} {} {} --target {} {} {}", blob(), small, c.x, c.y + 3 * (hi.y - lo.y), c.z, c.x, c.y, c.z));
  ASSERT_EQ(down.code, 0) << down.out;
  EXPECT_TRUE(has(down, "parallel to the view direction; using")) << down.out;
}

TEST(CliInput, TraceCountsTheRaysItAnswersAsMisses) {
  std::vector<Ray> rays(100, Ray{{0, 0, -10}, 0.0f, {0, 0, 1}, 0.0f});  // tmax = 0: Embree's layout, tfar unset
  rays[0].org.x = std::nanf("");
  rays[1].tmin = 5.0f;
  rays[1].tmax = 1.0f;
  rays[2].dir = {0, 0, 0};
  io::write_rays_npy(tmp("odd_rays.npy"), rays);
  const CliResult r = run("trace " + blob() + " --rays " + tmp("odd_rays.npy") + " --out " + tmp("odd_hits.npy"));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(has(r, "1 of 100 rays have NaN components")) << r.out;
  EXPECT_TRUE(has(r, "1 of 100 rays have tmin > tmax")) << r.out;
  EXPECT_TRUE(has(r, "1 of 100 rays have a zero direction")) << r.out;
  EXPECT_TRUE(has(r, "99 of 100 rays have tmax = 0")) << r.out;
}

TEST(CliInput, RenderShadesDepthAndNormals) {
  for (const char* shade : {"depth", "normal", "cells"}) {
    const std::string out = tmp(std::string("shade_") + shade + ".png");
    const CliResult r = run("render " + blob() + " --width 200 --height 160 --repeat 1 --shade " + shade + " -o " + out);
    ASSERT_EQ(r.code, 0) << shade << ": " << r.out;
    EXPECT_GT(std::filesystem::file_size(out), 500u) << shade;
  }
  const CliResult embree = run("render " + blob() + " --backend embree --shade cells -o " + tmp("e.png"));
  if (backend_available(Backend::Embree)) {
    EXPECT_EQ(embree.code, 2) << embree.out;
    EXPECT_FALSE(has(embree, "reading")) << embree.out;
  }
}

TEST(CliInput, TraceAddsNormalsAndTheFilesFaces) {
  // A quad (face 0: triangles 0 and 1) and a triangle (face 1: triangle 2), seen from above.
  std::ofstream(tmp("faces.obj")) << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0.5\nv 3 0 0.5\nv 2 1 0.5\nf 1 2 3 4\nf 5 6 7\n";
  const std::vector<Ray> rays = {{{0.75f, 0.25f, 1}, 0, {0, 0, -1}, kInf}, {{0.25f, 0.75f, 1}, 0, {0, 0, -1}, kInf},
                                 {{2.2f, 0.2f, 1}, 0, {0, 0, -1}, kInf}, {{5, 5, 1}, 0, {0, 0, -1}, kInf}};
  io::write_rays_npy(tmp("face_rays.npy"), rays);
  const CliResult r = run("trace " + tmp("faces.obj") + " --normals --faces --rays " + tmp("face_rays.npy") + " --out " + tmp("face_hits.npy"));
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string bytes = io::read_file_bytes(tmp("face_hits.npy"));
  EXPECT_NE(bytes.find("('v', '<f4'), ('nx', '<f4'), ('ny', '<f4'), ('nz', '<f4'), ('face', '<i4')]"), std::string::npos);
  struct Record {
    Hit hit;
    float n[3];
    int32_t face;
  };
  static_assert(sizeof(Record) == 32);
  ASSERT_GE(bytes.size(), rays.size() * sizeof(Record));
  std::vector<Record> out(rays.size());
  std::memcpy(out.data(), bytes.data() + bytes.size() - out.size() * sizeof(Record), out.size() * sizeof(Record));
  const int32_t prims[] = {0, 1, 2, -1}, faces[] = {0, 0, 1, -1};
  for (size_t i = 0; i < rays.size(); ++i) {
    EXPECT_EQ(out[i].hit.prim, prims[i]) << i;
    EXPECT_EQ(out[i].face, faces[i]) << i;
    EXPECT_EQ(out[i].n[2], i < 3 ? 1.0f : 0.0f) << i;
  }
  io::write_rays_npy(tmp("face_rays.npy"), rays);
  ASSERT_EQ(run("build " + tmp("faces.obj") + " -o " + tmp("faces.oct")).code, 0);
  // The .oct file keeps the faces (its geometry table): the same answers from it.
  const CliResult oct = run("trace " + tmp("faces.oct") + " --normals --faces --rays " + tmp("face_rays.npy") + " --out " + tmp("face_hits2.npy"));
  ASSERT_EQ(oct.code, 0) << oct.out;
  EXPECT_EQ(io::read_file_bytes(tmp("face_hits2.npy")), bytes);
}

}  // namespace
}  // namespace octrace::test
