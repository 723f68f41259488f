// PLY and OBJ input: every encoding the issue names, and clear errors on malformed files.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>
#include <fstream>

#include "octrace/file_io.h"
#include "mesh_files.h"
#include "octrace/error.h"
#include "octrace/mesh.h"

namespace octrace {
namespace {

using test::expect_error;
using test::temp_file;

template <class T>
void put(std::string& s, T v, bool big_endian) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian) std::reverse(b, b + sizeof(T));
  s.append(b, sizeof(T));
}

/// A unit square as one quad plus one triangle, with extra properties everywhere.
std::string square_ply(const std::string& format, bool doubles, const std::string& index_type) {
  std::string h = "ply\nformat " + format + " 1.0\ncomment test\nelement vertex 5\n";
  const std::string vt = doubles ? "double" : "float";
  h += "property " + vt + " x\nproperty " + vt + " y\nproperty uchar red\nproperty " + vt + " z\n";
  h += "element face 2\nproperty uchar flags\nproperty list uchar " + index_type + " vertex_indices\n";
  h += "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n";
  const float v[5][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5f, 0.5f, 1}};
  if (format == "ascii") {
    for (auto& p : v) h += std::to_string(p[0]) + " " + std::to_string(p[1]) + " 200 " + std::to_string(p[2]) + "\n";
    h += "7 4 0 1 2 3\n0 3 0 1 4\n0 1\n";
    return h;
  }
  const bool be = format == "binary_big_endian";
  for (auto& p : v) {
    for (int a = 0; a < 2; ++a) doubles ? put<double>(h, p[a], be) : put<float>(h, p[a], be);
    put<uint8_t>(h, 200, be);
    doubles ? put<double>(h, p[2], be) : put<float>(h, p[2], be);
  }
  auto idx = [&](uint32_t i) {
    if (index_type == "ushort") put<uint16_t>(h, static_cast<uint16_t>(i), be);
    else if (index_type == "uint") put<uint32_t>(h, i, be);
    else put<int32_t>(h, static_cast<int32_t>(i), be);
  };
  put<uint8_t>(h, 7, be);
  put<uint8_t>(h, 4, be);
  for (uint32_t i : {0, 1, 2, 3}) idx(i);
  put<uint8_t>(h, 0, be);
  put<uint8_t>(h, 3, be);
  for (uint32_t i : {0, 1, 4}) idx(i);
  put<int32_t>(h, 0, be);
  put<int32_t>(h, 1, be);
  return h;
}

void expect_square(const Mesh& m) {
  ASSERT_EQ(m.vertex_count(), 5u);
  ASSERT_EQ(m.triangle_count(), 3u);  // quad fan-triangulated + triangle
  EXPECT_EQ(m.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 1, 4}));
  EXPECT_FLOAT_EQ(m.positions[3 * 4 + 2], 1.0f);
  EXPECT_FLOAT_EQ(m.positions[3 * 2 + 1], 1.0f);
}

TEST(Ply, ReadsEveryEncoding) {
  int k = 0;
  for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"})
    for (bool doubles : {false, true})
      for (const char* index : {"int", "uint", "ushort"}) {
        SCOPED_TRACE(std::string(format) + (doubles ? " double " : " float ") + index);
        expect_square(load_mesh(temp_file("square" + std::to_string(k++) + ".ply", square_ply(format, doubles, index))));
      }
}

TEST(Ply, ReadsGzip) {
  const std::string plain = square_ply("binary_little_endian", false, "int");
  const std::string path = ::testing::TempDir() + "square.ply.gz";
  gzFile gz = gzopen(path.c_str(), "wb");
  gzwrite(gz, plain.data(), static_cast<unsigned>(plain.size()));
  gzclose(gz);
  expect_square(load_mesh(path));
}

TEST(Ply, RoundTripsThroughTheWriter) {
  const Mesh m = load_mesh(temp_file("rt.ply", square_ply("ascii", false, "int")));
  const std::string path = ::testing::TempDir() + "rt_out.ply";
  save_ply(m, path);
  const Mesh back = load_mesh(path);
  EXPECT_EQ(back.positions, m.positions);
  EXPECT_EQ(back.indices, m.indices);
}


TEST(Ply, RejectsMalformedFilesWithTheirPlace) {
  const std::string good = square_ply("binary_little_endian", false, "int");
  const std::string ascii = square_ply("ascii", false, "int");
  expect_error("e1.ply", "hello\n", "not a PLY file");
  expect_error("e2.ply", "ply\nformat ascii 1.0\nelement vertex 3\n", "no end_header");
  expect_error("e3.ply", good.substr(0, good.size() - 20), "runs past the end of the file");
  expect_error("e4.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
               "absurd count");
  expect_error("e5.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                         "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
               "line 13: face 0 uses vertex 7");
  expect_error("e6.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                         "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n",
               "has 2 vertices");
  expect_error("e7.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 zero\n1 1 1\n",
               "line 8: not a number");
  expect_error("e8.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n", "unknown format");
  expect_error("e9.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n", "lacks an x, y or z");
  expect_error("e10.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n", "unknown property type");
  expect_error("e11.ply", ascii.substr(0, ascii.size() - 12), "unexpected end of file");
  expect_error("e15.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                         "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n          \n",
               "record ends too early");
  expect_error("e12.ply", "ply\nformat ascii 1.0\nelement vertex 99999999999999999999\nend_header\n", "malformed element");
  expect_error("e13.ply", "", "not a PLY file");
  expect_error("e14.xyz", "", "unknown mesh format");
}

TEST(Obj, ReadsPolygonsAndChecksIndices) {
  const Mesh m = load_mesh(temp_file("sq.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\nf 1 2 3 4\nf 1 2 5\n"));
  EXPECT_EQ(m.vertex_count(), 5u);
  EXPECT_EQ(m.triangle_count(), 3u);
  // The quad's two triangles are face 0, the triangle face 1.
  EXPECT_EQ(m.faces, (std::vector<uint32_t>{0, 0, 1}));
  expect_error("bad.obj", "v 0 0 0\nv 1 0 0\n# a comment\nf 1 2 2\n\nf 1 2 9\n", "line 6: the face uses vertex 9, but the file has 2");
  expect_error("garbage.obj", "this is not\nan OBJ file at all\n", "no triangles");
  EXPECT_THROW(load_mesh(::testing::TempDir() + "does_not_exist.obj"), Error);
}

TEST(Obj, TrianglesAloneKeepNoFaceMap) {
  const Mesh m = load_mesh(temp_file("tri.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n"));
  EXPECT_EQ(m.triangle_count(), 2u);
  EXPECT_TRUE(m.faces.empty());
  EXPECT_EQ(m.face_of(1), 1u);
}

TEST(MeshFiles, WrittenInTheFormatTheirNameSays) {
  Mesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0.3f};
  m.indices = {0, 1, 2};
  for (const char* name : {"w.obj", "w.ply"}) {
    const std::string path = ::testing::TempDir() + name;
    save_mesh(m, path);
    const Mesh back = load_mesh(path);
    EXPECT_EQ(back.positions, m.positions) << name;
    EXPECT_EQ(back.indices, m.indices) << name;
  }
  EXPECT_EQ(io::read_file_bytes(::testing::TempDir() + "w.obj").substr(0, 1), "#");
  EXPECT_THROW(save_mesh(m, ::testing::TempDir() + "w.stl"), Error);
}

}  // namespace
}  // namespace octrace

namespace octrace {
namespace {

/// A memory budget of 1 MiB (OCTRACE_MAX_MEMORY_MIB) while it lives.
struct OneMiBBudget {
  OneMiBBudget() { setenv("OCTRACE_MAX_MEMORY_MIB", "1", 1); }
  ~OneMiBBudget() { unsetenv("OCTRACE_MAX_MEMORY_MIB"); }
};

TEST(MemoryBudget, GzipIsCheckedAsItInflates) {
  // A gzip header and then garbage; then 3 MiB of zeros under a 1 MiB budget.
  expect_error("corrupt.ply.gz", std::string("\x1f\x8b\x08\x00\x00\x00\x00\x00\x00\x03", 10) + std::string(64, '\x7f'), "corrupt gzip data after 0 bytes");
  const std::string path = ::testing::TempDir() + "zeros.ply.gz";
  gzFile gz = gzopen(path.c_str(), "wb");
  ASSERT_NE(gz, nullptr);
  const std::string zeros(3u << 20, '\0');
  gzwrite(gz, zeros.data(), static_cast<unsigned>(zeros.size()));
  gzclose(gz);
  const OneMiBBudget budget;
  test::expect_load_error(path, "decompresses to more than 1 MiB");
}

TEST(MemoryBudget, FilesLargerThanTheBudgetAreRefusedBeforeReading) {
  const std::string path = ::testing::TempDir() + "big.ply";
  std::ofstream(path, std::ios::binary) << std::string(3u << 20, ' ');  // 3 MiB
  const OneMiBBudget budget;
  test::expect_load_error(path, "more than the memory budget");
}

}  // namespace
}  // namespace octrace
