// derive_hierarchy: the leaves tile the root in Morton order (leaf_keys), so the leaves below
// any cube of the subdivision are one run of that order, and the cube's octants split the run
// where the key's three bits of the next level change. One pass down the runs rebuilds every
// inner cell; cubes without a triangle below are left out (kNoCell), so a descent never enters
// the empty space the walk steps through leaf by leaf.
#include "hierarchy.h"

namespace octrace {

namespace {

struct Builder {
  OctreeData& o;

  /// The reference of the cube at `level` over leaves [first, last) (in key order).
  uint32_t cube(size_t first, size_t last, uint32_t level) {
    if (last - first == 1 || level >= o.key_level) {  // one leaf (a valid octree has no other at key_level)
      const uint32_t address = o.leaf_cells[first];
      return o.cells[address + cell::kTriCount] ? kLeafRef | address : kNoCell;
    }
    const auto index = static_cast<uint32_t>(o.hierarchy.size());
    o.hierarchy.push_back(HierarchyNode{});
    const uint32_t shift = 3 * (o.key_level - level - 1);
    bool any = false;
    size_t begin = first;
    for (uint32_t c = 0; c < 8; ++c) {
      size_t end = begin;
      while (end < last && ((o.leaf_keys[end] >> shift) & 7u) == c) ++end;
      const uint32_t ref = end > begin ? cube(begin, end, level + 1) : kNoCell;
      o.hierarchy[index].child[c] = ref;
      any |= ref != kNoCell;
      begin = end;
    }
    if (!any) o.hierarchy.resize(index);  // nothing below: its subtree added no node either
    return any ? index : kNoCell;
  }
};

}  // namespace

void derive_hierarchy(OctreeData& o) {
  o.hierarchy.clear();
  o.hierarchy_root = o.leaf_count == 0 ? kNoCell : Builder{o}.cube(0, o.leaf_count, 0);
}

}  // namespace octrace
