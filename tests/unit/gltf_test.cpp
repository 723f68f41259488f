// glTF 2.0 through tinygltf: embedded, binary and external buffers read alike, node transforms
// applied, strips and fans unrolled, and hostile files refused with a message.
#include <gtest/gtest.h>

#include <cstring>

#include "mesh_files.h"

namespace octrace {
namespace {

using test::expect_error;
using test::temp_file;

/// Two triangles of the unit square as float positions and uint32 indices, 48 + 24 bytes.
std::string square_buffer() {
  const float p[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  const uint32_t i[6] = {0, 1, 2, 0, 2, 3};
  return std::string(reinterpret_cast<const char*>(p), sizeof p) + std::string(reinterpret_cast<const char*>(i), sizeof i);
}

std::string base64(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < in.size(); i += 3) {
    const uint32_t n = static_cast<uint8_t>(in[i]) << 16 | (i + 1 < in.size() ? static_cast<uint8_t>(in[i + 1]) << 8 : 0) |
                       (i + 2 < in.size() ? static_cast<uint8_t>(in[i + 2]) : 0);
    out += k[n >> 18 & 63];
    out += k[n >> 12 & 63];
    out += i + 1 < in.size() ? k[n >> 6 & 63] : '=';
    out += i + 2 < in.size() ? k[n & 63] : '=';
  }
  return out;
}

/// The glTF JSON of the square, placed by one node; `buffer` is the buffer's JSON (its uri).
std::string gltf_json(const std::string& buffer, const std::string& node = R"("translation": [10, 0, 0], "scale": [2, 2, 2])",
                      const std::string& indices = R"("indices": 1)", size_t index_count = 6) {
  return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0, )" + node + R"(}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, )" + indices + R"(}]}],
    "buffers": [)" + buffer + R"(],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 24}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                  {"bufferView": 1, "componentType": 5125, "count": )" + std::to_string(index_count) + R"(, "type": "SCALAR"}]})";
}

std::string embedded(const std::string& buffer = square_buffer()) {
  return R"({"byteLength": )" + std::to_string(buffer.size()) + R"(, "uri": "data:application/octet-stream;base64,)" + base64(buffer) + R"("})";
}

std::string glb(const std::string& json, const std::string& bin) {
  std::string j = json, b = bin;
  j.resize((j.size() + 3) / 4 * 4, ' ');
  b.resize((b.size() + 3) / 4 * 4, '\0');
  auto u32 = [](uint32_t x) { return std::string(reinterpret_cast<const char*>(&x), 4); };
  const uint32_t total = static_cast<uint32_t>(12 + 8 + j.size() + 8 + b.size());
  return "glTF" + u32(2) + u32(total) + u32(static_cast<uint32_t>(j.size())) + u32(0x4E4F534A) + j + u32(static_cast<uint32_t>(b.size())) +
         u32(0x004E4942) + b;
}

/// The square scaled by 2 and moved by 10 along x, as triangles (0, 1, 2) and (0, 2, 3).
void expect_placed_square(const Mesh& m, const std::string& what) {
  ASSERT_EQ(m.triangle_count(), 2u) << what;
  const std::vector<float> want = {10, 0, 0, 12, 0, 0, 12, 2, 0, 10, 2, 0};
  EXPECT_EQ(m.positions, want) << what;
  EXPECT_EQ(m.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3})) << what;
}

TEST(Gltf, EmbeddedBinaryAndExternalBuffersReadAlike) {
  expect_placed_square(load_mesh(temp_file("square.gltf", gltf_json(embedded()))), "data URI");
  expect_placed_square(load_mesh(temp_file("square.glb", glb(gltf_json(R"({"byteLength": 72})"), square_buffer()))), ".glb");
  temp_file("square.bin", square_buffer());
  expect_placed_square(load_mesh(temp_file("external.gltf", gltf_json(R"({"byteLength": 72, "uri": "square.bin"})"))), "external .bin");
  // From memory no file is read: an external buffer is refused.
  EXPECT_THROW(parse_gltf("external.gltf", gltf_json(R"({"byteLength": 72, "uri": "square.bin"})")), Error);
}

TEST(Gltf, MatricesAndStripsAndFans) {
  // A column-major matrix moving by (0, 0, 5); the four vertices as a strip and as a fan.
  const std::string matrix = R"("matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 5, 1])";
  const Mesh moved = load_mesh(temp_file("matrix.gltf", gltf_json(embedded(), matrix)));
  ASSERT_EQ(moved.vertex_count(), 4u);
  EXPECT_EQ(moved.positions[2], 5.0f);
  const Mesh strip = load_mesh(temp_file("strip.gltf", gltf_json(embedded(), matrix, R"("mode": 5)")));
  EXPECT_EQ(strip.indices, (std::vector<uint32_t>{0, 1, 2, 2, 1, 3}));  // every other triangle flipped
  const Mesh fan = load_mesh(temp_file("fan.gltf", gltf_json(embedded(), matrix, R"("mode": 6)")));
  EXPECT_EQ(fan.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
}

TEST(Gltf, RejectsHostileFilesWithAMessage) {
  expect_error("garbage.gltf", "{ this is not json", "not a glTF file octrace can read");
  expect_error("past.gltf", gltf_json(embedded(), R"("scale": [1, 1, 1])", R"("indices": 1)", 7), "index accessor 1 reaches past its buffer");
  std::string bad = square_buffer();
  const uint32_t nine = 9;
  std::memcpy(bad.data() + 48 + 8, &nine, 4);
  expect_error("index.gltf", gltf_json(embedded(bad)), "index 2 names vertex 9 of 4");
  const std::string cycle = R"({"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"children": [1]}, {"children": [0]}]})";
  expect_error("cycle.gltf", cycle, "cycle");
  expect_error("empty.gltf", R"({"asset": {"version": "2.0"}})", "no triangles");
}

}  // namespace
}  // namespace octrace
