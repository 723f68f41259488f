// The GPU backends (paper §5): the octree walk and the Aila-Laine BVH traversal, the same
// traverse_octree.h and traverse_bvh.h the CPU runs, one CUDA thread per ray. Built from
// cuda/cuda_backend.cu when CMake finds a CUDA compiler; otherwise no_cuda.cpp says so.
#pragma once
#include <memory>
#include <string>

#include "octrace/backend.h"

namespace octrace {

/// Whether this octrace has the CUDA backends and a CUDA device to run them; when not, `why`
/// (if given) says which is missing.
bool cuda_available(std::string* why = nullptr);

/// How the kernels are launched.
struct CudaLaunch {
  unsigned block = 64;      ///< threads a block: 64 consecutive rays, an 8x8 tile of rays in Morton order
  bool persistent = false;  ///< BVH: Aila & Laine's persistent threads (warps fetch rays from a global counter)
};

/// Backend::CudaOctree or Backend::CudaBvh on `mesh`, built on the CPU and uploaded once.
/// Throws octrace::Error when cuda_available() is false, naming what is missing, or when a CUDA
/// call fails, naming the call.
std::unique_ptr<Accelerator> make_cuda_accelerator(Backend backend, const Mesh& mesh, const OctreeOptions& options, const CudaLaunch& launch = {});

}  // namespace octrace
