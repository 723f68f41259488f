// The .npy interface: round trip, the exact hits dtype, and errors on anything else.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "octrace/file_io.h"
#include "octrace/npy.h"
#include "octrace/error.h"

namespace octrace {
namespace {

TEST(Npy, RaysRoundTrip) {
  std::vector<Ray> rays(100);
  for (size_t i = 0; i < rays.size(); ++i) rays[i] = {{float(i), 1, 2}, 0.5f, {0, 0, -1}, kInf};
  const std::string path = ::testing::TempDir() + "rays.npy";
  io::write_rays_npy(path, rays);
  const auto back = io::read_rays_npy(path);
  ASSERT_EQ(back.size(), rays.size());
  EXPECT_EQ(std::memcmp(back.data(), rays.data(), rays.size() * sizeof(Ray)), 0);
}

TEST(Npy, HitsHaveTheStructuredDtype) {
  const std::string path = ::testing::TempDir() + "hits.npy";
  io::write_hits_npy(path, std::vector<Hit>(3));
  const std::string bytes = io::read_file_bytes(path);
  EXPECT_NE(bytes.find("[('t', '<f4'), ('prim', '<i4'), ('u', '<f4'), ('v', '<f4')]"), std::string::npos);
  EXPECT_NE(bytes.find("'shape': (3,)"), std::string::npos);
  EXPECT_EQ((bytes.size() - 3 * sizeof(Hit)) % 64, 0u);  // header padded to 64 bytes
}

TEST(Npy, RejectsOtherArrays) {
  std::vector<Ray> rays(4);
  const std::string good = ::testing::TempDir() + "good.npy";
  io::write_rays_npy(good, rays);
  const std::string bytes = io::read_file_bytes(good);
  auto variant = [&](const std::string& name, std::string b) {
    const std::string p = ::testing::TempDir() + name;
    std::ofstream(p, std::ios::binary) << b;
    return p;
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string b = bytes;
    b.replace(b.find(from), from.size(), to);
    return b;
  };
  EXPECT_THROW(io::read_rays_npy(variant("a.npy", replaced("'<f4'", "'<f8'"))), Error);
  EXPECT_THROW(io::read_rays_npy(variant("b.npy", replaced("(4, 8)", "(4, 7)"))), Error);
  EXPECT_THROW(io::read_rays_npy(variant("c.npy", replaced("(4, 8)", "(5, 8)"))), Error);
  EXPECT_THROW(io::read_rays_npy(variant("d.npy", replaced("'<f4'", "'<i4'"))), Error);
  EXPECT_THROW(io::read_rays_npy(variant("h.npy", replaced("'<f4'", "'>f4'"))), Error);
  EXPECT_THROW(io::read_rays_npy(variant("i.npy", replaced("False", "Maybe"))), Error);
  EXPECT_THROW(io::read_rays_npy(variant("e.npy", bytes.substr(0, bytes.size() - 1))), Error);
  EXPECT_THROW(io::read_rays_npy(variant("f.npy", "not numpy")), Error);
  EXPECT_THROW(io::read_rays_npy(variant("g.npy", replaced("(4, 8)", "(99999999999999999, 8)"))), Error);
}

/// A .npy file of `values` (little-endian doubles or floats) with the header's dtype, order
/// and shape as given.
std::string npy_bytes(const std::string& descr, bool fortran, const std::string& shape, const std::string& data) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") + ", 'shape': " + shape + ", }";
  dict.append((64 - (10 + dict.size() + 1) % 64) % 64, ' ');
  dict += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out.push_back(static_cast<char>(dict.size() & 0xFF));
  out.push_back(static_cast<char>(dict.size() >> 8));
  return out + dict + data;
}

template <class T>
std::string raw(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

TEST(Npy, RaysAsNumPyUsersHoldThem) {
  // Three rays as a (3, 8) float64 array, in C and in Fortran order, and as (3, 6) float32.
  const double r[3][8] = {{1, 2, 3, 0.5, 0, 0, -1, 9}, {4, 5, 6, 0, 1, 0, 0, 1e30}, {0.1, 0.2, 0.3, 0, 0, 1, 0, 2}};
  std::vector<double> c, f;
  for (const auto& row : r) c.insert(c.end(), row, row + 8);
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 3; ++i) f.push_back(r[i][j]);
  std::vector<float> six;
  for (const auto& row : r)
    for (int j : {0, 1, 2, 4, 5, 6}) six.push_back(static_cast<float>(row[j]));
  for (const auto& [name, bytes] : {std::pair{"c64.npy", npy_bytes("<f8", false, "(3, 8)", raw(c))},
                                    std::pair{"f64.npy", npy_bytes("<f8", true, "(3, 8)", raw(f))},
                                    std::pair{"six.npy", npy_bytes("<f4", false, "(3, 6)", raw(six))}}) {
    const std::string path = ::testing::TempDir() + name;
    std::ofstream(path, std::ios::binary) << bytes;
    std::string converted;
    const auto rays = io::read_rays_npy(path, &converted);
    ASSERT_EQ(rays.size(), 3u) << name;
    EXPECT_FALSE(converted.empty()) << name;
    const bool sixes = std::string(name) == "six.npy";
    for (int i = 0; i < 3; ++i) {
      const float* got = &rays[i].org.x;
      for (int j = 0; j < 8; ++j) {
        const float want = sixes && j == 3 ? 0.0f : sixes && j == 7 ? kInf : static_cast<float>(r[i][j]);
        EXPECT_EQ(got[j], want) << name << " ray " << i << " field " << j;
      }
    }
  }
  std::string converted = "?";
  std::vector<Ray> plain(2);
  const std::string path = ::testing::TempDir() + "plain.npy";
  io::write_rays_npy(path, plain);
  io::read_rays_npy(path, &converted);
  EXPECT_TRUE(converted.empty()) << converted;
}

}  // namespace
}  // namespace octrace
