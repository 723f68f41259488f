#include "octrace/error.h"

#include <cstdio>
#include <cstdlib>

namespace octrace {

void check_failed(const char* cond, const char* file, int line) {
  std::fprintf(stderr, "octrace: internal error: %s:%d: check failed: %s\n", file, line, cond);
  std::abort();
}

}  // namespace octrace
