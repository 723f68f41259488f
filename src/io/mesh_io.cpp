// Format dispatch by extension, and the PLY writer.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "octrace/file_io.h"
#include "octrace/error.h"
#include "octrace/mesh.h"

namespace octrace {

namespace {
bool ends_with(std::string s, const std::string& suffix) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
}  // namespace

Mesh load_mesh(const std::string& path) {
  Mesh mesh;
  // read_file_bytes() unpacks gzip whatever the name, so x.obj.gz reads as x.obj.
  const std::string name = ends_with(path, ".gz") ? path.substr(0, path.size() - 3) : path;
  if (ends_with(name, ".ply")) mesh = load_ply(path);
  else if (ends_with(name, ".obj")) mesh = load_obj(path);
  else if (ends_with(name, ".stl")) mesh = load_stl(path);
  else if (ends_with(name, ".off")) mesh = load_off(path);
  else if (ends_with(name, ".gltf") || ends_with(name, ".glb")) mesh = load_gltf(path);
  else throw Error(path + ": unknown mesh format (expected .ply, .obj, .stl or .off, each optionally .gz, or .gltf or .glb)");
  if (mesh.triangle_count() == 0)
    throw Error(path + ": no triangles (" + std::to_string(mesh.vertex_count()) + " vertices, no face): not a mesh this reader understands");
  return mesh;
}

void check_mesh_output(const std::string& path) {
  if (!ends_with(path, ".ply") && !ends_with(path, ".obj"))
    throw Error(path + ": cannot write meshes as '" + io::extension_of(path) + "'; name the file .ply or .obj");
  io::check_writable(path);
}

void save_mesh(const Mesh& mesh, const std::string& path) {
  check_mesh_output(path);
  if (ends_with(path, ".obj")) save_obj(mesh, path);
  else save_ply(mesh, path);
}

void save_obj(const Mesh& mesh, const std::string& path) {
  std::string out = "# written by octrace\n";
  char line[96];
  for (size_t i = 0; i < mesh.vertex_count(); ++i) {
    // %.9g: every float reads back as itself.
    std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", mesh.positions[3 * i], mesh.positions[3 * i + 1], mesh.positions[3 * i + 2]);
    out += line;
  }
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    std::snprintf(line, sizeof line, "f %u %u %u\n", mesh.indices[3 * t] + 1, mesh.indices[3 * t + 1] + 1, mesh.indices[3 * t + 2] + 1);
    out += line;
  }
  io::write_file_atomic(path, out);
}

void Mesh::note_face(uint32_t face, size_t first) {
  const size_t n = triangle_count();
  if (faces.empty()) {
    if (first == face && n == first + 1) return;  // still the identity
    faces.resize(first);
    for (size_t i = 0; i < first; ++i) faces[i] = static_cast<uint32_t>(i);
  }
  faces.resize(n, face);
}

uint32_t Mesh::geometry_of(uint32_t prim) const {
  const auto after = std::upper_bound(geometry_first.begin(), geometry_first.end(), prim);
  return after == geometry_first.begin() ? 0 : static_cast<uint32_t>(after - geometry_first.begin() - 1);
}

bool Mesh::face_triangles(uint32_t geometry, uint32_t face, uint32_t& first, uint32_t& count) const {
  const size_t geometries = geometry_first.empty() ? 1 : geometry_first.size();
  if (triangle_count() == 0 || geometry >= geometries) return false;
  const size_t begin = geometry_first.empty() ? 0 : geometry_first[geometry];
  const size_t end = geometry + 1 < geometries ? geometry_first[geometry + 1] : triangle_count();
  if (faces.empty()) {  // triangle i of the geometry is its face i
    if (face >= end - begin) return false;
    first = static_cast<uint32_t>(begin + face), count = 1;
    return true;
  }
  // A geometry's faces are in file order, each one's triangles together.
  const auto lo = std::lower_bound(faces.begin() + begin, faces.begin() + end, face), hi = std::upper_bound(lo, faces.begin() + end, face);
  if (lo == hi) return false;
  first = static_cast<uint32_t>(lo - faces.begin()), count = static_cast<uint32_t>(hi - lo);
  return true;
}

uint32_t Mesh::append_geometry(const Mesh& other) {
  const size_t first_vertex = vertex_count(), first_triangle = triangle_count();
  if (first_vertex + other.vertex_count() > UINT32_MAX || first_triangle + other.triangle_count() >= UINT32_MAX)
    throw Error(name + ": more than 2^32 - 1 vertices or triangles in one scene");
  if (first_triangle == 0 && geometry_first.empty()) {  // the first geometry: a copy
    const std::string keep = name.empty() ? other.name : name;
    *this = other;
    name = keep;
    return 0;
  }
  if (geometry_first.empty()) geometry_first.push_back(0);
  if (!faces.empty() || !other.faces.empty()) {
    // Faces count within their geometry (face_of): the identity where a geometry kept none.
    std::vector<uint32_t> all(first_triangle + other.triangle_count());
    for (size_t i = 0; i < first_triangle; ++i) all[i] = face_of(static_cast<uint32_t>(i));
    for (size_t i = 0; i < other.triangle_count(); ++i) all[first_triangle + i] = other.face_of(static_cast<uint32_t>(i));
    faces = std::move(all);
  }
  const auto id = static_cast<uint32_t>(geometry_first.size());
  geometry_first.push_back(static_cast<uint32_t>(first_triangle));
  positions.insert(positions.end(), other.positions.begin(), other.positions.end());
  indices.reserve(indices.size() + other.indices.size());
  for (const uint32_t i : other.indices) indices.push_back(i + static_cast<uint32_t>(first_vertex));
  return id;
}

std::vector<Vec3> face_normals(const Mesh& mesh) {
  std::vector<Vec3> normals(mesh.triangle_count(), Vec3{0, 0, 0});
  for (uint32_t i = 0; i < normals.size(); ++i) {
    const Triangle t = mesh.triangle(i);
    const Vec3 n = cross(t.v1 - t.v0, t.v2 - t.v0);
    const float len = std::sqrt(dot(n, n));
    if (len > 0.0f && is_finite_f(len)) normals[i] = n * (1.0f / len);
  }
  return normals;
}

bool Mesh::bounds(Vec3& lo, Vec3& hi) const {
  lo = {kInf, kInf, kInf};
  hi = {-kInf, -kInf, -kInf};
  for (const uint32_t i : indices) {
    if (i >= vertex_count()) continue;
    const Vec3 v = vertex(i);
    if (!is_finite(v)) continue;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], v[a]);
      hi[a] = std::max(hi[a], v[a]);
    }
  }
  if (lo.x <= hi.x) return true;
  lo = {0, 0, 0};
  hi = {1, 1, 1};
  return false;
}

void save_ply(const Mesh& mesh, const std::string& path) {
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment written by octrace\n";
  out += "element vertex " + std::to_string(mesh.vertex_count()) + "\nproperty float x\nproperty float y\nproperty float z\n";
  out += "element face " + std::to_string(mesh.triangle_count()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  const size_t header = out.size();
  out.resize(header + mesh.positions.size() * 4 + mesh.triangle_count() * 13);
  char* p = out.data() + header;
  if (!mesh.positions.empty()) std::memcpy(p, mesh.positions.data(), mesh.positions.size() * 4);
  p += mesh.positions.size() * 4;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    *p++ = 3;
    std::memcpy(p, &mesh.indices[3 * t], 12);
    p += 12;
  }
  io::write_file_atomic(path, out);
}

}  // namespace octrace
