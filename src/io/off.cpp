// Object File Format (OFF): "OFF", then "V F E", V vertex lines and F face lines "n i1 ... in"
// (0-based). Variants with colors, normals or texture coordinates (COFF, NOFF, STOFF, ...) put
// more numbers on a vertex line; only the first three are read. Polygons are fan-triangulated
// and keep their face (Mesh::faces). Counts are checked against the bytes left before anything
// is allocated.
#include "octrace/file_io.h"
#include "octrace/error.h"
#include "octrace/mesh.h"
#include "text_lines.h"

namespace octrace {

Mesh load_off(const std::string& path) { return parse_off(path, io::read_file_bytes(path)); }

Mesh parse_off(const std::string& path, const std::string& text) {
  io::TextLines in(path, text);
  if (!in.next()) throw Error(path + ": empty file, not an OFF file");
  std::string_view magic = in.word();
  if (magic.size() < 3 || magic.substr(magic.size() - 3) != "OFF") in.fail("not an OFF file (no 'OFF' magic word)");
  if (magic.find('4') != std::string_view::npos || magic.find('n') != std::string_view::npos) in.fail("'" + std::string(magic) + "': only 3D OFF files are read");
  // The counts may follow the magic word on its line, or come on the next.
  if (!in.more() && !in.next()) in.fail("no vertex and face counts");
  // A vertex line holds at least "0 0 0\n", a face line "3 0 1 2\n": counts beyond what the
  // bytes left can hold are refused before anything is allocated.
  const uint64_t vertices = in.count("the vertex count", UINT64_MAX >> 1), faces = in.count("the face count", UINT64_MAX >> 1);
  if (vertices > in.remaining() / 6 || faces > in.remaining() / 8)
    in.fail("the header declares " + std::to_string(vertices) + " vertices and " + std::to_string(faces) + " faces, but only " +
            std::to_string(in.remaining()) + " bytes follow");
  Mesh mesh;
  mesh.name = path;
  mesh.positions.reserve(3 * vertices);
  for (uint64_t v = 0; v < vertices; ++v) {
    if (!in.next()) in.fail("the file ends after " + std::to_string(v) + " of " + std::to_string(vertices) + " vertices");
    for (int a = 0; a < 3; ++a) mesh.positions.push_back(in.number("a vertex coordinate"));
  }
  std::vector<uint32_t> poly;
  for (uint64_t f = 0; f < faces; ++f) {
    if (!in.next()) in.fail("the file ends after " + std::to_string(f) + " of " + std::to_string(faces) + " faces");
    const uint64_t n = in.count("the face's vertex count", in.remaining() / 2 + 16);
    if (n < 3) in.fail("a face of " + std::to_string(n) + " vertices (needs 3)");
    poly.resize(n);
    for (uint64_t k = 0; k < n; ++k) {
      const uint64_t i = in.count("a vertex index", UINT64_MAX >> 1);
      if (i >= vertices) in.fail("the face uses vertex " + std::to_string(i) + ", but there are " + std::to_string(vertices) + " (counted from 0)");
      poly[k] = static_cast<uint32_t>(i);
    }
    const size_t before = mesh.triangle_count();
    for (uint64_t k = 1; k + 1 < n; ++k) mesh.indices.insert(mesh.indices.end(), {poly[0], poly[k], poly[k + 1]});
    mesh.note_face(static_cast<uint32_t>(f), before);
    if (mesh.triangle_count() > 0x7FFFFFFFull) in.fail("more than 2^31 triangles");
  }
  return mesh;
}

}  // namespace octrace
