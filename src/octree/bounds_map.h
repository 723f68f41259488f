// The cube map of the scene's bounds (OctreeView::bounds_map), derived at build or load.
#pragma once

#include "octrace/octree.h"

namespace octrace {

/// Fills bounds_map, bounds_faces and bounds_level of `o` from its boxes and scene bounds
/// (both already derived); empty when the octree has no triangles.
void derive_bounds_map(OctreeData& o);

}  // namespace octrace
