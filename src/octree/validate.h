// Structural checks of an octree's arrays, shared by the loader and the tests.
#pragma once
#include <string>

#include "octrace/octree.h"

namespace octrace {

/// Checks that the records are well formed and in order, that the leaves tile the root in
/// Morton order, that every face link is in range, geometrically adjacent, 4:1 balanced and
/// symmetric, that triangles and cube-map entries are valid; then derives the locator arrays.
/// Throws octrace::Error naming `name` and the first defect found.
void validate_octree(Octree& octree, const std::string& name);

}  // namespace octrace
