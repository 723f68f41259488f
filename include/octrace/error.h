// Two tiers of errors: octrace::Error for bad input or I/O (a user can fix it), with the file and the
// place in it; OCTRACE_CHECK for internal invariants, always on, on the host.
#pragma once
#include <stdexcept>
#include <string>

namespace octrace {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

/// A caller's argument that cannot be used (a shape, a NaN vertex, an index out of range), named
/// first in the message: the Python package raises it as ValueError.
class ArgumentError : public Error {
 public:
  using Error::Error;
};

[[noreturn]] void check_failed(const char* cond, const char* file, int line);

}  // namespace octrace

#define OCTRACE_CHECK(cond) \
  ((cond) ? (void)0 : ::octrace::check_failed(#cond, __FILE__, __LINE__))
