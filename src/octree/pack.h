// From the balanced build tree to the paper's four arrays (§3), with the face links.
#pragma once
#include "build_tree.h"
#include "octrace/octree.h"

namespace octrace {

/// Links every leaf face to its 0, 1 or 4 neighbors and writes cells, tris, boxes and the
/// cube map into `out` (whose frame, root_lo and root_size, is already set). The triangles'
/// coordinates come from `mesh`, indexed like the tree's triangles (the tree keeps no copy of
/// them: 40 bytes a triangle, 380 MiB at 10M triangles), and go into the leaves' blocks
/// (triangle_run.h). The tree's nodes are freed once they are read, before the derived arrays.
void link_and_pack(BuildTree& tree, const Mesh& mesh, uint32_t map_level_cap, unsigned threads,
                   OctreeData& out, double* link_ms, double* pack_ms);

}  // namespace octrace
