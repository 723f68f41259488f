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
