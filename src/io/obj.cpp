// Wavefront OBJ through tinyobjloader (Debian's libtinyobjloader-dev): all shapes merged,
// polygons triangulated by the library, indices checked here.
#include <tiny_obj_loader.h>

#include <limits>

#include "file_bytes.h"
#include "octrace/error.h"
#include "octrace/mesh.h"

namespace octrace {

Mesh load_obj(const std::string& path) { return parse_obj(path, io::read_file_bytes(path)); }

Mesh parse_obj(const std::string& path, const std::string& text) {
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  // Geometry only: materials are never read (an empty material text, no search path).
  if (!reader.ParseFromString(text, "", config)) throw Error(path + ": " + (reader.Error().empty() ? "cannot parse" : reader.Error()));
  const auto& attrib = reader.GetAttrib();
  Mesh mesh;
  mesh.name = path;
  mesh.positions.assign(attrib.vertices.begin(), attrib.vertices.end());
  const size_t nv = mesh.vertex_count();
  for (const auto& shape : reader.GetShapes()) {
    size_t first = 0;
    for (size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f) {
      const size_t n = shape.mesh.num_face_vertices[f];
      if (n != 3) throw Error(path + ": shape '" + shape.name + "' face " + std::to_string(f) + " has " + std::to_string(n) + " vertices after triangulation");
      for (size_t k = 0; k < 3; ++k) {
        const int idx = shape.mesh.indices[first + k].vertex_index;
        if (idx < 0 || static_cast<size_t>(idx) >= nv)
          throw Error(path + ": shape '" + shape.name + "' face " + std::to_string(f) + " uses vertex " +
                      std::to_string(idx + 1) + " of " + std::to_string(nv));
        mesh.indices.push_back(static_cast<uint32_t>(idx));
      }
      first += n;
    }
  }
  if (mesh.triangle_count() > static_cast<size_t>(std::numeric_limits<int32_t>::max()))
    throw Error(path + ": more than 2^31 triangles");
  return mesh;
}

}  // namespace octrace
