// The build's and the loader's hot loops, compiled twice by the compiler itself: for the x86-64
// baseline and for AVX2 (x86-64-v3), the copy chosen when the program loads (GCC's and Clang's
// target_clones, an ELF ifunc). The library is compiled for the baseline, so that one binary runs
// on any x86-64 (src/cpu/kernels.h); these loops ran 10-20% more instructions there (the box
// tests of the subdivision, the derived bounds: docs/results.md). Every copy performs the same
// IEEE operations (-ffp-contract=off), so both build the same octree, byte for byte.
//
// What a clone calls without inlining stays baseline code: a clone only makes what it inlines
// faster, and never runs an AVX2 instruction on a CPU without AVX2.
#pragma once

#if defined(OCTRACE_HAVE_ISA_KERNELS) && defined(__linux__) && defined(__x86_64__) && !defined(__CUDACC__)
#define OCTRACE_AVX2_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define OCTRACE_AVX2_CLONES
#endif

/// For what a clone must inline to gain (its callers' inlining differs from the baseline's).
#if defined(__GNUC__)
#define OCTRACE_CLONE_INLINE [[gnu::always_inline]] inline
#else
#define OCTRACE_CLONE_INLINE inline
#endif
