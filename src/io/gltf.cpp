// glTF 2.0 (.gltf with its buffers, or .glb) through tinygltf (Debian's libtinygltf-dev): the
// triangles of every mesh the default scene's nodes place, in world space (node matrices or
// translation, rotation, scale, down the node tree), primitives in order. Images are never
// decoded. Every accessor is checked against its buffer before it is read, every index against
// the vertices, so a hostile file fails with a message.
#include <tiny_gltf.h>

#include <array>
#include <cstring>
#include <filesystem>

#include "octrace/file_io.h"
#include "octrace/error.h"
#include "octrace/mesh.h"

namespace octrace {

namespace {

using Matrix = std::array<double, 16>;  // column-major, as glTF writes it
constexpr Matrix kIdentity = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

Matrix multiply(const Matrix& a, const Matrix& b) {
  Matrix c{};
  for (int col = 0; col < 4; ++col)
    for (int row = 0; row < 4; ++row)
      for (int k = 0; k < 4; ++k) c[col * 4 + row] += a[k * 4 + row] * b[col * 4 + k];
  return c;
}

/// The node's own transform: its matrix, or T * R * S.
Matrix local_matrix(const tinygltf::Node& n) {
  if (n.matrix.size() == 16) {
    Matrix m;
    std::copy(n.matrix.begin(), n.matrix.end(), m.begin());
    return m;
  }
  const double x = n.rotation.size() == 4 ? n.rotation[0] : 0, y = n.rotation.size() == 4 ? n.rotation[1] : 0,
               z = n.rotation.size() == 4 ? n.rotation[2] : 0, w = n.rotation.size() == 4 ? n.rotation[3] : 1;
  const double s[3] = {n.scale.size() == 3 ? n.scale[0] : 1, n.scale.size() == 3 ? n.scale[1] : 1, n.scale.size() == 3 ? n.scale[2] : 1};
  // Columns of the rotation of the unit quaternion (x, y, z, w), each times its scale.
  const double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w)},
                          {2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w)},
                          {2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)}};
  Matrix m = kIdentity;
  for (int col = 0; col < 3; ++col)
    for (int row = 0; row < 3; ++row) m[col * 4 + row] = r[col][row] * s[col];
  for (int a = 0; a < 3; ++a) m[12 + a] = n.translation.size() == 3 ? n.translation[a] : 0;
  return m;
}

class Reader {
 public:
  Reader(const std::string& path, const tinygltf::Model& model) : path_(path), model_(model) {}

  Mesh read() {
    mesh_.name = path_;
    const int scene = model_.defaultScene >= 0 ? model_.defaultScene : 0;
    if (static_cast<size_t>(scene) < model_.scenes.size()) {
      for (int n : model_.scenes[scene].nodes) add_node(n, kIdentity, 0);
    } else {  // no scene: every mesh once, untransformed
      for (size_t m = 0; m < model_.meshes.size(); ++m) add_mesh(static_cast<int>(m), kIdentity);
    }
    return std::move(mesh_);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw Error(path_ + ": " + what); }

  void add_node(int n, const Matrix& parent, size_t depth) {
    if (n < 0 || static_cast<size_t>(n) >= model_.nodes.size()) fail("node " + std::to_string(n) + " does not exist");
    if (depth > model_.nodes.size()) fail("the node tree has a cycle (through node " + std::to_string(n) + ")");
    const tinygltf::Node& node = model_.nodes[n];
    const Matrix world = multiply(parent, local_matrix(node));
    if (node.mesh >= 0) add_mesh(node.mesh, world);
    for (int child : node.children) add_node(child, world, depth + 1);
  }

  /// The accessor's bytes after checking that `count` elements of `element` bytes each, at its
  /// stride, lie inside its buffer.
  const unsigned char* bytes_of(int index, size_t element, size_t& stride, const char* what) const {
    if (index < 0 || static_cast<size_t>(index) >= model_.accessors.size()) fail(std::string(what) + " accessor " + std::to_string(index) + " does not exist");
    const tinygltf::Accessor& a = model_.accessors[index];
    if (a.sparse.isSparse) fail(std::string(what) + " accessor " + std::to_string(index) + " is sparse, which octrace does not read");
    if (a.bufferView < 0 || static_cast<size_t>(a.bufferView) >= model_.bufferViews.size())
      fail(std::string(what) + " accessor " + std::to_string(index) + " has no buffer view");
    const tinygltf::BufferView& view = model_.bufferViews[a.bufferView];
    if (view.buffer < 0 || static_cast<size_t>(view.buffer) >= model_.buffers.size()) fail("buffer view " + std::to_string(a.bufferView) + " has no buffer");
    const std::vector<unsigned char>& data = model_.buffers[view.buffer].data;
    stride = view.byteStride ? view.byteStride : element;
    const uint64_t start = static_cast<uint64_t>(view.byteOffset) + a.byteOffset;
    const uint64_t span = a.count == 0 ? 0 : static_cast<uint64_t>(stride) * (a.count - 1) + element;
    if (a.count > (uint64_t(1) << 40) || stride < element || a.byteOffset + span > view.byteLength || view.byteOffset > data.size() ||
        view.byteLength > data.size() - view.byteOffset)
      fail(std::string(what) + " accessor " + std::to_string(index) + " reaches past its buffer");
    return data.data() + start;
  }

  void add_mesh(int m, const Matrix& world) {
    if (m < 0 || static_cast<size_t>(m) >= model_.meshes.size()) fail("mesh " + std::to_string(m) + " does not exist");
    for (const tinygltf::Primitive& p : model_.meshes[m].primitives) {
      const int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
      if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) continue;  // points, lines
      const auto position = p.attributes.find("POSITION");
      if (position == p.attributes.end()) fail("mesh " + std::to_string(m) + " has a primitive without POSITION");
      size_t stride = 0;
      const unsigned char* pos = bytes_of(position->second, 12, stride, "POSITION");  // checks the index too
      const tinygltf::Accessor& pa = model_.accessors[position->second];
      if (pa.type != TINYGLTF_TYPE_VEC3 || pa.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
        fail("mesh " + std::to_string(m) + ": POSITION must be float VEC3 (quantized positions are not read)");
      const auto base = static_cast<uint32_t>(mesh_.vertex_count());
      if (mesh_.vertex_count() + pa.count > 0xFFFFFFFFull) fail("more than 2^32 vertices");
      for (size_t i = 0; i < pa.count; ++i) {
        float v[3];
        std::memcpy(v, pos + i * stride, 12);
        for (int row = 0; row < 3; ++row)
          mesh_.positions.push_back(static_cast<float>(world[row] * v[0] + world[4 + row] * v[1] + world[8 + row] * v[2] + world[12 + row]));
      }
      std::vector<uint32_t> order;  // the primitive's vertex order
      if (p.indices >= 0) {
        if (static_cast<size_t>(p.indices) >= model_.accessors.size()) fail("index accessor " + std::to_string(p.indices) + " does not exist");
        const tinygltf::Accessor& ia = model_.accessors[p.indices];
        const size_t width = ia.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ? 1 : ia.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                             : ia.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT                                                         ? 4 : 0;
        if (width == 0 || ia.type != TINYGLTF_TYPE_SCALAR) fail("mesh " + std::to_string(m) + ": indices must be unsigned byte, short or int scalars");
        const unsigned char* idx = bytes_of(p.indices, width, stride, "index");
        order.resize(ia.count);
        for (size_t i = 0; i < ia.count; ++i) {
          uint32_t k = 0;
          std::memcpy(&k, idx + i * stride, width);  // little-endian, as glTF is
          if (k >= pa.count) fail("mesh " + std::to_string(m) + ": index " + std::to_string(i) + " names vertex " + std::to_string(k) + " of " + std::to_string(pa.count));
          order[i] = k;
        }
      } else {
        order.resize(pa.count);
        for (size_t i = 0; i < pa.count; ++i) order[i] = static_cast<uint32_t>(i);
      }
      auto add = [&](uint32_t a, uint32_t b, uint32_t c) { mesh_.indices.insert(mesh_.indices.end(), {base + a, base + b, base + c}); };
      if (mode == TINYGLTF_MODE_TRIANGLES)
        for (size_t i = 0; i + 2 < order.size(); i += 3) add(order[i], order[i + 1], order[i + 2]);
      else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP)  // every other triangle flipped, to keep the winding
        for (size_t i = 0; i + 2 < order.size(); ++i) i % 2 ? add(order[i + 1], order[i], order[i + 2]) : add(order[i], order[i + 1], order[i + 2]);
      else
        for (size_t i = 1; i + 1 < order.size(); ++i) add(order[0], order[i], order[i + 1]);
      if (mesh_.triangle_count() > 0x7FFFFFFFull) fail("more than 2^31 triangles");
    }
  }

  const std::string& path_;
  const tinygltf::Model& model_;
  Mesh mesh_;
};

// Images are not decoded: octrace reads geometry.
bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) { return true; }

struct Files {
  bool allowed;  ///< false for bytes in memory (fuzzing, a test): no buffer is read from disk
};

bool file_exists(const std::string& p, void* user) { return static_cast<Files*>(user)->allowed && std::filesystem::exists(p); }
std::string expand(const std::string& p, void*) { return p; }
bool read_whole(std::vector<unsigned char>* out, std::string* err, const std::string& p, void* user) {
  if (!static_cast<Files*>(user)->allowed) {
    if (err) *err = "external buffer '" + p + "' is not read from bytes in memory";
    return false;
  }
  try {
    const std::string bytes = io::read_file_bytes(p);  // the memory budget applies
    out->assign(bytes.begin(), bytes.end());
    return true;
  } catch (const Error& e) {
    if (err) *err = e.what();
    return false;
  }
}
bool no_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err = "octrace writes no glTF";
  return false;
}

Mesh parse(const std::string& path, const std::string& bytes, const std::string& folder, bool read_buffers) {
  tinygltf::TinyGLTF loader;
  Files files{read_buffers};
  loader.SetImageLoader(skip_image, nullptr);
  loader.SetFsCallbacks({file_exists, expand, read_whole, no_write, &files});
  tinygltf::Model model;
  std::string err, warn;
  const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  if (bytes.size() > 0xFFFFFFFFull) throw Error(path + ": larger than 4 GiB");
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const bool ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, data, static_cast<unsigned>(bytes.size()), folder)
                         : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), static_cast<unsigned>(bytes.size()), folder);
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    throw Error(path + ": not a glTF file octrace can read: " + (err.empty() ? "tinygltf gave no reason" : err));
  }
  return Reader(path, model).read();
}

}  // namespace

Mesh load_gltf(const std::string& path) {
  return parse(path, io::read_file_bytes(path), std::filesystem::path(path).parent_path().string(), true);
}

Mesh parse_gltf(const std::string& name, const std::string& bytes) { return parse(name, bytes, "", false); }

}  // namespace octrace
