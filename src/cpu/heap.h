// Freed heap memory handed back to the kernel. glibc keeps the pages of freed blocks resident
// (it trims only the heap's top), so a build's later stages would stack on the pages of the
// earlier stages' temporaries; the build's peak resident memory is what issue 13 weighs.
#pragma once
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace octrace {

inline void return_freed_memory() {
#if defined(__GLIBC__)
  malloc_trim(0);  // every arena, free pages in the middle of the heap too (glibc >= 2.8)
#endif
}

}  // namespace octrace
