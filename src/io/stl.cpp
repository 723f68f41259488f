// STL, binary and ASCII. Binary: an 80-byte header, a triangle count, then 50 bytes a triangle
// (normal, three vertices, attribute word); ASCII: "solid", then "facet normal ... outer loop,
// vertex x y z (three times), endloop, endfacet". A binary file may begin with "solid" too, so
// a file whose size is exactly what its count says is read as binary. STL shares no vertices:
// each triangle brings its own three (the normals are not read; hits compute their own).
#include <cstring>

#include "octrace/file_io.h"
#include "octrace/error.h"
#include "octrace/mesh.h"
#include "text_lines.h"

namespace octrace {

namespace {

constexpr size_t kHeader = 84, kRecord = 50;

void add_triangle(Mesh& mesh, const float v[9]) {
  const auto base = static_cast<uint32_t>(mesh.vertex_count());
  mesh.positions.insert(mesh.positions.end(), v, v + 9);
  mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2});
}

Mesh parse_binary(const std::string& path, const std::string& bytes) {
  uint32_t n;
  std::memcpy(&n, bytes.data() + 80, 4);
  if ((bytes.size() - kHeader) / kRecord != n || (bytes.size() - kHeader) % kRecord != 0)
    throw Error(path + ": binary STL declares " + std::to_string(n) + " triangles (" + std::to_string(kHeader + uint64_t(n) * kRecord) +
                " bytes), but the file has " + std::to_string(bytes.size()));
  if (n > 0x7FFFFFFFu / 3) throw Error(path + ": more than 2^31 / 3 triangles");
  Mesh mesh;
  mesh.name = path;
  mesh.positions.reserve(9 * size_t(n));
  mesh.indices.reserve(3 * size_t(n));
  for (uint32_t t = 0; t < n; ++t) {
    float v[9];
    std::memcpy(v, bytes.data() + kHeader + size_t(t) * kRecord + 12, sizeof v);  // past the normal
    add_triangle(mesh, v);
  }
  return mesh;
}

Mesh parse_ascii(const std::string& path, const std::string& text) {
  io::TextLines in(path, text);
  Mesh mesh;
  mesh.name = path;
  if (!in.next()) throw Error(path + ": empty file, not an STL file");
  in.expect("solid");
  for (;;) {
    if (!in.next()) in.fail("the file ends before 'endsolid'");
    const std::string_view w = in.word();
    if (w == "endsolid") return mesh;
    if (w != "facet") in.fail("expected 'facet' or 'endsolid', found '" + std::string(w) + "'");
    if (!in.next()) in.fail("the file ends inside a facet");
    in.expect("outer");
    in.expect("loop");
    float v[9];
    for (int k = 0; k < 3; ++k) {
      if (!in.next()) in.fail("the file ends inside a facet");
      const std::string_view vw = in.word();
      if (vw != "vertex") in.fail(vw == "endloop" ? "a facet of " + std::to_string(k) + " vertices (needs 3)" : "expected 'vertex', found '" + std::string(vw) + "'");
      for (int a = 0; a < 3; ++a) v[3 * k + a] = in.number("a vertex coordinate");
    }
    if (!in.next()) in.fail("the file ends inside a facet");
    const std::string_view end = in.word();
    if (end != "endloop") in.fail(end == "vertex" ? "a facet of more than 3 vertices" : "expected 'endloop', found '" + std::string(end) + "'");
    if (!in.next()) in.fail("the file ends inside a facet");
    in.expect("endfacet");
    add_triangle(mesh, v);
    if (mesh.triangle_count() > 0x7FFFFFFFu / 3) in.fail("more than 2^31 / 3 triangles");
  }
}

}  // namespace

Mesh load_stl(const std::string& path) { return parse_stl(path, io::read_file_bytes(path)); }

Mesh parse_stl(const std::string& path, const std::string& bytes) {
  if (bytes.size() >= kHeader) {
    uint32_t n;
    std::memcpy(&n, bytes.data() + 80, 4);
    if (bytes.size() == kHeader + uint64_t(n) * kRecord) return parse_binary(path, bytes);
  }
  const size_t start = bytes.find_first_not_of(" \t\r\n");
  if (start != std::string::npos && bytes.compare(start, 5, "solid") == 0) return parse_ascii(path, bytes);
  if (bytes.size() < kHeader) throw Error(path + ": " + std::to_string(bytes.size()) + " bytes: neither a binary STL (84 bytes at least) nor an ASCII one ('solid')");
  return parse_binary(path, bytes);
}

}  // namespace octrace
