// Runs the octrace command line as a user would, for the tests of what it says and does.
#pragma once
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace octrace::test {

struct CliResult {
  int code;         ///< exit status, -1 when killed
  std::string out;  ///< stdout and stderr together
};

/// `prefix`: what the shell puts before the program: environment assignments ("NAME=value"),
/// or a program that runs it (an emulator).
inline CliResult run(const std::string& args, const std::string& prefix = "") {
  const std::string cmd = (prefix.empty() ? "" : prefix + " ") + std::string(OCTRACE_CLI) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  CliResult r{-1, ""};
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// A file name in the test's temporary folder.
inline std::string tmp(const std::string& name) { return ::testing::TempDir() + "cli_" + name; }

}  // namespace octrace::test
