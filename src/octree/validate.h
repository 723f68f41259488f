// Structural checks of an octree's arrays, shared by the loader and the tests.
#pragma once
#include <string>

#include "octrace/octree.h"

namespace octrace {

/// Checks that the records are well formed and in order, that the leaves tile the root in
/// Morton order, that every face link is in range, geometrically adjacent, 4:1 balanced and
/// symmetric, that triangles and cube-map entries are valid. Throws octrace::Error naming
/// `name` and the first defect found.
void validate_octree(const Octree& octree, const std::string& name);

/// The loader's: the same checks on arrays just read, deriving the arrays the walk reads
/// beside them (OctreeData::derive_from_index) as they go.
void validate_and_derive(OctreeData& o, const std::string& name);

}  // namespace octrace
