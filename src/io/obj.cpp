// Wavefront OBJ through tinyobjloader (Debian's libtinyobjloader-dev): all shapes merged,
// polygons fan-triangulated here so that every triangle keeps its face (Mesh::faces), indices
// checked here and reported as the file writes them: its line, and 1-based.
#include <tiny_obj_loader.h>

#include <limits>

#include "octrace/file_io.h"
#include "octrace/error.h"
#include "octrace/mesh.h"

namespace octrace {

namespace {

/// The line number (1-based) of each face record ("f ...") of the text, in order: where
/// tinyobjloader's faces come from, since it keeps no line numbers.
std::vector<uint32_t> face_lines(const std::string& text) {
  std::vector<uint32_t> lines;
  uint32_t line = 1;
  for (size_t i = 0; i < text.size(); ++line) {
    size_t k = i;
    while (k < text.size() && (text[k] == ' ' || text[k] == '\t')) ++k;
    if (k + 1 < text.size() && text[k] == 'f' && (text[k + 1] == ' ' || text[k + 1] == '\t')) lines.push_back(line);
    const size_t end = text.find('\n', i);
    i = end == std::string::npos ? text.size() : end + 1;
  }
  return lines;
}

}  // namespace

Mesh load_obj(const std::string& path) { return parse_obj(path, io::read_file_bytes(path)); }

Mesh parse_obj(const std::string& path, const std::string& text) {
  tinyobj::ObjReaderConfig config;
  config.triangulate = false;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  // Geometry only: materials are never read (an empty material text, no search path).
  if (!reader.ParseFromString(text, "", config)) throw Error(path + ": " + (reader.Error().empty() ? "cannot parse" : reader.Error()));
  const auto& attrib = reader.GetAttrib();
  Mesh mesh;
  mesh.name = path;
  mesh.positions.assign(attrib.vertices.begin(), attrib.vertices.end());
  const size_t nv = mesh.vertex_count();
  std::vector<uint32_t> lines;  // read only for a message
  uint32_t face = 0;
  auto where = [&]() {
    if (lines.empty()) lines = face_lines(text);
    return face < lines.size() ? "line " + std::to_string(lines[face]) : "face " + std::to_string(face + 1);
  };
  std::vector<uint32_t> poly;
  for (const auto& shape : reader.GetShapes()) {
    size_t first = 0;
    for (size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f, ++face) {
      const size_t n = shape.mesh.num_face_vertices[f];
      if (n < 3) throw Error(path + ": " + where() + ": a face of " + std::to_string(n) + " vertices (needs 3)");
      poly.resize(n);
      for (size_t k = 0; k < n; ++k) {
        const int idx = shape.mesh.indices[first + k].vertex_index;
        if (idx < 0 || static_cast<size_t>(idx) >= nv)
          throw Error(path + ": " + where() + ": the face uses vertex " + std::to_string(idx + 1) + ", but the file has " +
                      std::to_string(nv) + " (vertices count from 1)");
        poly[k] = static_cast<uint32_t>(idx);
      }
      const size_t before = mesh.triangle_count();
      for (size_t k = 1; k + 1 < n; ++k) mesh.indices.insert(mesh.indices.end(), {poly[0], poly[k], poly[k + 1]});
      mesh.note_face(face, before);
      first += n;
      if (mesh.triangle_count() > static_cast<size_t>(std::numeric_limits<int32_t>::max())) throw Error(path + ": more than 2^31 triangles");
    }
  }
  return mesh;
}

}  // namespace octrace
