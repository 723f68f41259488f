// A second translation unit that includes the device headers, linked with compile_check.cu and
// tables.cu: proves that a program of several .cu files links (one definition of the device
// tables, every header function inline).
#include "octrace/device/traverse_octree.h"

__global__ void occluded_octree_kernel(octrace::OctreeView view, const octrace::Ray* rays, octrace::Hit* hits, int count) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < count) hits[i] = octrace::trace_octree<octrace::Query::Any>(view, rays[i]);
}
