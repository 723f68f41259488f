// The .npy interface: round trip, the exact hits dtype, and errors on anything else.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "io/file_bytes.h"
#include "io/npy.h"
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
  EXPECT_THROW(io::read_rays_npy(variant("d.npy", replaced("False", "True "))), Error);
  EXPECT_THROW(io::read_rays_npy(variant("e.npy", bytes.substr(0, bytes.size() - 1))), Error);
  EXPECT_THROW(io::read_rays_npy(variant("f.npy", "not numpy")), Error);
  EXPECT_THROW(io::read_rays_npy(variant("g.npy", replaced("(4, 8)", "(99999999999999999, 8)"))), Error);
}

}  // namespace
}  // namespace octrace
