// Host/device portability for the code shared by the CPU and CUDA backends.
#pragma once

#if defined(__CUDACC__)
#define OCTRACE_HD __host__ __device__
#else
#define OCTRACE_HD
#endif

// One binary, every x86-64 at full speed (issue 13, item 6): the host's traversal kernels are
// compiled once per instruction set (src/cpu/kernels.cpp, for x86-64, AVX2 and AVX-512) and
// picked at run time by cpuid (src/cpu/kernels.h). Each compilation puts the functions of these
// headers in its own inline namespace, OCTRACE_ISA, so that the copies never share a name: the
// linker keeps one definition per name, and had the AVX-512 copy of a function that the
// compiler did not inline been the one kept, a machine without AVX-512 would have run it.
// The types the kernels exchange with the rest of the library (Ray, Hit, the views) stay
// outside, one type for all; their member functions are OCTRACE_HD_INLINE, so that no copy of
// them is emitted at all (tests/isa_symbols.sh checks both rules on the compiled objects).
#ifndef OCTRACE_ISA
#define OCTRACE_ISA isa_base
#endif
#define OCTRACE_ISA_BEGIN inline namespace OCTRACE_ISA {
#define OCTRACE_ISA_END }
#if defined(__CUDACC__)
#define OCTRACE_HD_INLINE __host__ __device__ __forceinline__
#else
#define OCTRACE_HD_INLINE __attribute__((always_inline)) inline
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
OCTRACE_HD_INLINE T read_only(const T* p) {
#if defined(__CUDA_ARCH__)
  return __ldg(p);
#else
  return *p;
#endif
}
