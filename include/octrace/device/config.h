// Host/device portability for the code shared by the CPU and CUDA backends.
#pragma once

#if defined(__CUDACC__)
#define OCTRACE_HD __host__ __device__
#else
#define OCTRACE_HD
#endif

// Internal invariant that is cheap enough to keep in device code only in debug builds.
#if !defined(NDEBUG) && !defined(__CUDA_ARCH__)
#include <cassert>
#define OCTRACE_DCHECK(cond) assert(cond)
#else
#define OCTRACE_DCHECK(cond) ((void)0)
#endif

/// A load from the structure, which no kernel writes: on the device through the read-only data
/// cache (__ldg; paper §5 reads cells, triangles and boxes through the texture path), on the
/// host a plain load.
template <class T>
OCTRACE_HD inline T read_only(const T* p) {
#if defined(__CUDA_ARCH__)
  return __ldg(p);
#else
  return *p;
#endif
}
