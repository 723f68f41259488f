// Keeps the host+device traversals compiling under nvcc until the CUDA backend lands: the same
// trace_octree() and trace_bvh() the CPU calls, in kernels. Built when CMake finds a CUDA
// compiler; never run.
#include "octrace/device/brute_force.h"
#include "octrace/device/traverse_bvh.h"
#include "octrace/device/traverse_octree.h"

__global__ void trace_octree_kernel(octrace::OctreeView view, const octrace::Ray* rays, octrace::Hit* hits, int count) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < count) hits[i] = octrace::trace_octree(view, rays[i]);
}

__global__ void trace_bvh_kernel(octrace::BvhView view, const octrace::Ray* rays, octrace::Hit* hits, int count) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < count) hits[i] = octrace::trace_bvh(view, rays[i]);
}

__global__ void trace_brute_force_kernel(const octrace::Triangle* tris, unsigned n, const octrace::Ray* rays, octrace::Hit* hits,
                                         int count) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < count) hits[i] = octrace::trace_brute_force(tris, n, rays[i]);
}
