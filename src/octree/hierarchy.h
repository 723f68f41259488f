// The octree's inner cells, derived from its leaves (HierarchyNode, device/octree_view.h).
#pragma once

#include "octrace/octree.h"

namespace octrace {

/// Sets o.hierarchy and o.hierarchy_root from the leaves' keys, boxes and triangle counts.
void derive_hierarchy(OctreeData& o);

}  // namespace octrace
