// Triangle meshes in: files (PLY, OBJ) and the built-in procedural scene.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "device/triangle.h"

namespace octrace {

/// An indexed triangle mesh; polygons are fan-triangulated on load, so triangle i is the
/// `prim` index every hit reports.
struct Mesh {
  std::vector<float> positions;   ///< x y z per vertex
  std::vector<uint32_t> indices;  ///< three vertex indices per triangle
  /// The file's face of each triangle, where a polygon was split into several (its index in
  /// the file's face list); empty while triangle i is face i.
  std::vector<uint32_t> faces;
  /// The first triangle of each geometry, where several meshes were put in one scene (Scene,
  /// scene.h: hits name the geometry and its own face); empty for one geometry.
  std::vector<uint32_t> geometry_first;
  std::string name;               ///< file name or scene description, for messages

  size_t vertex_count() const { return positions.size() / 3; }
  size_t triangle_count() const { return indices.size() / 3; }
  /// The face that triangle `prim` comes from, counted in its geometry (its file's face list).
  uint32_t face_of(uint32_t prim) const {
    if (!faces.empty()) return faces[prim];
    return geometry_first.empty() ? prim : prim - geometry_first[geometry_of(prim)];
  }
  /// The geometry that triangle `prim` belongs to (0 for a mesh of one).
  uint32_t geometry_of(uint32_t prim) const;
  /// The triangles [first, first + count) made from face `face` of geometry `geometry` (count 1
  /// for a triangle, more for a polygon); false when there is no such geometry or face.
  bool face_triangles(uint32_t geometry, uint32_t face, uint32_t& first, uint32_t& count) const;
  /// Appends `other`'s triangles as a new geometry, its faces counted from 0 again; returns the
  /// new geometry's index.
  uint32_t append_geometry(const Mesh& other);
  /// Says that the triangles from `first` on were made from face `face` of the file; the map
  /// is started (with the identity before it) by the first face that is not one triangle.
  void note_face(uint32_t face, size_t first);
  Vec3 vertex(uint32_t i) const { return {positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]}; }
  /// Bounding box of the finite vertices that triangles use; false (and the unit cube) when
  /// there are none.
  bool bounds(Vec3& lo, Vec3& hi) const;
  /// Triangle i as a traversal record (with prim = i).
  Triangle triangle(uint32_t i) const {
    return {vertex(indices[3 * i]), vertex(indices[3 * i + 1]), vertex(indices[3 * i + 2]), i};
  }
  /// Every triangle as a traversal record, in order: what the brute force tests.
  std::vector<Triangle> triangles() const {
    std::vector<Triangle> t(triangle_count());
    for (uint32_t i = 0; i < t.size(); ++i) t[i] = triangle(i);
    return t;
  }
};

/// Unit face normals by triangle index, in the triangles' winding (zero for degenerate or
/// non-finite triangles).
std::vector<Vec3> face_normals(const Mesh& mesh);

/// Reads a mesh file by its extension: PLY (ASCII, binary little or big endian), OBJ, STL
/// (binary or ASCII), OFF, each optionally gzip-compressed (name.ply.gz, ...), or glTF (.gltf,
/// .glb).
/// Throws octrace::Error naming the file and the place on malformed input, and for a file
/// with no triangle (a mesh file that reads as nothing is a wrong file, not an empty scene).
Mesh load_mesh(const std::string& path);
Mesh load_ply(const std::string& path);
Mesh load_obj(const std::string& path);
Mesh load_stl(const std::string& path);
Mesh load_off(const std::string& path);
/// glTF 2.0, .gltf (its buffers read from beside it) or .glb: the default scene's triangles in
/// world space.
Mesh load_gltf(const std::string& path);
/// The same readers over bytes already in memory; `name` is used in messages.
Mesh parse_ply(const std::string& name, const std::string& bytes);
Mesh parse_obj(const std::string& name, const std::string& text);
Mesh parse_stl(const std::string& name, const std::string& bytes);
Mesh parse_off(const std::string& name, const std::string& text);
/// glTF from memory: embedded (data URI or .glb) buffers only; none is read from disk.
Mesh parse_gltf(const std::string& name, const std::string& bytes);

/// Writes a binary little-endian PLY (float x y z, `list uchar int` faces).
void save_ply(const Mesh& mesh, const std::string& path);
/// Writes a Wavefront OBJ (`v x y z` with every float's digits, `f a b c` 1-based).
void save_obj(const Mesh& mesh, const std::string& path);
/// Writes the format the extension names, .ply or .obj; throws octrace::Error for any other.
void save_mesh(const Mesh& mesh, const std::string& path);
/// Throws octrace::Error when save_mesh would refuse `path` or it cannot be written there.
void check_mesh_output(const std::string& path);

struct ProceduralOptions {
  uint64_t triangles = 350000;  ///< approximate; the result is within a few percent
  uint32_t seed = 1;
};
/// A closed, bumpy, scanned-looking surface (a star-shaped blob displaced by a sum of waves);
/// deterministic for a given seed and size. Allowed sizes: 10k to 10M triangles.
Mesh make_procedural_scene(const ProceduralOptions& options = {});

}  // namespace octrace
