// Mesh files written for a test, and the check that a broken one is refused with a message that
// names the file and says what is wrong.
#pragma once
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "octrace/error.h"
#include "octrace/mesh.h"

namespace octrace::test {

/// Writes `bytes` to `name` in the test's temporary folder; returns the path.
inline std::string temp_file(const std::string& name, const std::string& bytes) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

/// load_mesh(path) must throw octrace::Error naming the file and holding `fragment`.
inline void expect_load_error(const std::string& path, const std::string& fragment) {
  try {
    load_mesh(path);
    ADD_FAILURE() << path << ": no error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << path << ": " << what;
  }
}

/// The same for those bytes written to `name`.
inline void expect_error(const std::string& name, const std::string& bytes, const std::string& fragment) {
  expect_load_error(temp_file(name, bytes), fragment);
}

}  // namespace octrace::test
