// STL (binary, ASCII) and OFF: the same tetrahedron from every encoding, polygons with their
// faces, and errors that name the file and the line, counts checked before allocation.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "mesh_files.h"

namespace octrace {
namespace {

const float kTetra[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
const uint32_t kFaces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};

using test::expect_error;
std::string write(const std::string& name, const std::string& bytes) { return test::temp_file(name, bytes); }

std::string binary_stl(const std::string& header80) {
  std::string b = header80;
  b.resize(80, ' ');
  const uint32_t n = 4;
  b.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& f : kFaces) {
    b.append(12, '\0');  // the normal, not read
    for (uint32_t v : f) b.append(reinterpret_cast<const char*>(kTetra[v]), 12);
    b.append(2, '\0');
  }
  return b;
}

std::string ascii_stl() {
  std::string s = "solid tetra\n";
  for (const auto& f : kFaces) {
    s += "  facet normal 0 0 0\n    outer loop\n";
    for (uint32_t v : f) s += "      vertex " + std::to_string(kTetra[v][0]) + " " + std::to_string(kTetra[v][1]) + " " + std::to_string(kTetra[v][2]) + "\n";
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid tetra\n";
}

/// Triangle i's vertex k must be the tetrahedron's face i, vertex k.
void expect_tetra(const Mesh& m, const std::string& what) {
  ASSERT_EQ(m.triangle_count(), 4u) << what;
  for (uint32_t t = 0; t < 4; ++t) {
    const Triangle tri = m.triangle(t);
    const Vec3 v[3] = {tri.v0, tri.v1, tri.v2};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) EXPECT_EQ(v[k][a], kTetra[kFaces[t][k]][a]) << what << " triangle " << t;
  }
}


TEST(Stl, BinaryAndAsciiReadAlike) {
  expect_tetra(load_mesh(write("t.stl", binary_stl("binary tetra"))), "binary");
  expect_tetra(load_mesh(write("solid.stl", binary_stl("solid, though binary"))), "binary that begins with 'solid'");
  expect_tetra(load_mesh(write("a.stl", ascii_stl())), "ascii");
  expect_tetra(load_mesh(write("upper.STL", ascii_stl())), "upper-case extension");
}

TEST(Stl, RejectsMalformedFilesWithTheirPlace) {
  const std::string bin = binary_stl("x");
  expect_error("short.stl", bin.substr(0, bin.size() - 7), "declares 4 triangles");
  std::string absurd = bin;
  const uint32_t huge = 0xFFFFFFF0u;
  std::memcpy(absurd.data() + 80, &huge, 4);
  expect_error("absurd.stl", absurd, "declares 4294967280 triangles");
  expect_error("tiny.stl", "abc", "neither a binary STL");
  const std::string ascii = ascii_stl();
  const size_t loop_end = ascii.find("    endloop"), first_number = ascii.find("vertex ") + 7;
  expect_error("four.stl", ascii.substr(0, loop_end) + "      vertex 1 1 1\n" + ascii.substr(loop_end), "line 7: a facet of more than 3 vertices");
  expect_error("nan.stl", ascii.substr(0, first_number) + "x" + ascii.substr(first_number + 1), "line 4: expected a vertex coordinate (a number), found 'x");
  expect_error("cut.stl", ascii.substr(0, ascii.size() / 2), "the file ends");
}

TEST(Off, ReadsPolygonsCommentsAndColors) {
  std::string off = "OFF\n# a tetrahedron\n4 4 6\n";
  for (const auto& v : kTetra) off += std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  for (const auto& f : kFaces) off += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) + "\n";
  expect_tetra(load_mesh(write("t.off", off)), "off");
  const Mesh quad = load_mesh(write("q.off", "COFF 5 2 0\n0 0 0 255 0 0 255\n1 0 0 0 0 0 255\n1 1 0 0 0 0 255\n0 1 0 0 0 0 255\n"
                                             "0.5 0.5 1 0 0 0 255\n4 0 1 2 3 200 0 0\n3 0 1 4\n"));
  EXPECT_EQ(quad.triangle_count(), 3u);
  EXPECT_EQ(quad.faces, (std::vector<uint32_t>{0, 0, 1}));
}

TEST(Off, RejectsMalformedFilesWithTheirPlace) {
  expect_error("magic.off", "PLY\n3 1 0\n", "line 1: not an OFF file");
  expect_error("counts.off", "OFF\n999999999 1 0\n0 0 0\n", "line 2: the header declares 999999999 vertices and 1 faces, but only 6 bytes follow");
  expect_error("index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "line 6: the face uses vertex 3, but there are 3");
  expect_error("two.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "line 6: a face of 2 vertices");
  const std::string padding = "# a comment long enough for the counts\n";
  expect_error("cut.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n" + padding, "the file ends after 2 of 3 vertices");
  expect_error("word.off", "OFF\n3 1 0\n0 0 zero\n" + padding, "line 3: expected a vertex coordinate");
  expect_error("none.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "no triangles");
}

}  // namespace
}  // namespace octrace
