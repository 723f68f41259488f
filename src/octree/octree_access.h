// Write access to an Octree's arrays, for the build and the loader, which alone make one
// (octree.h), and for the tests that corrupt one on purpose to see the checks catch it.
#pragma once

#include "octrace/octree.h"

namespace octrace {

struct OctreeAccess {
  static OctreeData& data(Octree& octree) { return octree.d_; }
  static const OctreeData& data(const Octree& octree) { return octree.d_; }
};

}  // namespace octrace
