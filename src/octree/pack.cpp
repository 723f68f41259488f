#include "pack.h"

#include <algorithm>

#include "../cpu/clock.h"
#include "../cpu/heap.h"
#include "../cpu/parallel.h"
#include "../scene/leaf_blocks.h"
#include "octrace/error.h"

namespace octrace {

namespace {

/// Leaves in depth-first Morton order: the order of `cells`, `boxes` and `leaf_keys`.
std::vector<uint32_t> leaves_in_morton_order(const BuildTree& tree) {
  std::vector<uint32_t> order, stack = {0};
  while (!stack.empty()) {
    const uint32_t n = stack.back();
    stack.pop_back();
    if (tree.nodes[n].leaf()) {
      order.push_back(n);
      continue;
    }
    for (int c = 7; c >= 0; --c) stack.push_back(static_cast<uint32_t>(tree.nodes[n].first_child) + c);
  }
  return order;
}

/// The leaves across `face` of leaf `n`, whose rope there is `m`: 1, 4 in quadrant order, or 16
/// in quadrant order of quadrant order (entry 4q + s is sub-quadrant s of quadrant q, tables.h;
/// a leaf one level finer fills its quadrant's four entries). Returns their count.
int face_neighbors(const BuildTree& tree, uint32_t m, int face, uint32_t out[16]) {
  if (m == kNoNode) return 0;
  if (tree.nodes[m].leaf()) {
    out[0] = m;
    return 1;
  }
  // A finer neighbor: the children of m that touch the shared face, and theirs where those
  // are split too. The balance makes them leaves.
  const int a = face >> 1, b = (a + 1) % 3, c = (a + 2) % 3;
  const int near_side = (face & 1) ? 0 : 1;
  auto touching = [&](uint32_t node, int quadrant) {
    return static_cast<uint32_t>(tree.nodes[node].first_child + (near_side << a | (quadrant & 1) << b | (quadrant >> 1) << c));
  };
  bool deeper = false;
  for (int quadrant = 0; quadrant < 4; ++quadrant) deeper |= !tree.nodes[touching(m, quadrant)].leaf();
  for (int quadrant = 0; quadrant < 4; ++quadrant) {
    const uint32_t k = touching(m, quadrant);
    if (!deeper) {
      out[quadrant] = k;
      continue;
    }
    for (int sub = 0; sub < 4; ++sub) {
      const uint32_t j = tree.nodes[k].leaf() ? k : touching(k, sub);
      OCTRACE_CHECK(tree.nodes[j].leaf());
      out[4 * quadrant + sub] = j;
    }
  }
  return deeper ? 16 : 4;
}

}  // namespace

void link_and_pack(BuildTree& tree, const Mesh& mesh, uint32_t map_level_cap, unsigned threads,
                   OctreeData& out, double* link_ms, double* pack_ms) {
  auto t0 = Clock::now();
  const std::vector<uint32_t> order = leaves_in_morton_order(tree);
  const size_t leaves = order.size();
  OCTRACE_CHECK(leaves < 0xFFFFFFFFull);
  LargeArray<uint32_t> leaf_of(tree.nodes.size(), kNoCell);
  for (uint32_t i = 0; i < leaves; ++i) leaf_of[order[i]] = i;

  // Pass 1: each leaf's neighbors (kept per chunk of leaves, as nodes, until their addresses
  // are known) and its triangle block's size, hence record sizes and addresses.
  constexpr size_t kGrain = 4096;  // parallel_for's chunk c is leaves [c kGrain, (c + 1) kGrain)
  std::vector<std::vector<uint32_t>> neighbor_nodes((leaves + kGrain - 1) / kGrain);
  LargeArray<uint32_t> counts(leaves);
  LargeArray<uint64_t> address(leaves + 1, 0), tri_offset(leaves + 1, 0);
  Ropes rope = tree.ropes();
  // A vertex numbering per thread (leaf_blocks.h), at most max(64 MiB, 8 bytes a triangle) in
  // all: on a machine of many cores and a mesh of many vertices, these passes take fewer threads
  // rather than a numbering per core (64 of 10^8 vertices would be 12.8 GB).
  const size_t numbering_budget = std::max<size_t>(size_t{64} << 20, 8 * mesh.triangle_count());
  const auto link_threads = static_cast<unsigned>(std::clamp<size_t>(numbering_budget / std::max<size_t>(VertexNumbering::bytes(mesh.vertex_count()), 1), 1,
                                                                       thread_count(threads)));
  std::vector<VertexNumbering> numberings(worker_count(leaves, kGrain, link_threads), VertexNumbering(mesh.vertex_count()));
  parallel_for_workers(leaves, kGrain, [&](size_t begin, size_t end, unsigned worker) {
    std::vector<uint32_t>& nodes = neighbor_nodes[begin / kGrain];
    uint32_t found[16];
    VertexNumbering& scratch = numberings[worker];
    for (size_t i = begin; i < end; ++i) {
      uint32_t packed = 0;
      for (int f = 0; f < 6; ++f) {
        const int k = face_neighbors(tree, rope[order[i]][f], f, found);
        packed |= static_cast<uint32_t>(k == 16 ? cell::kSixteen : k) << (4 * f);
        nodes.insert(nodes.end(), found, found + k);
      }
      counts[i] = packed;
      const std::vector<uint32_t>& tris = tree.nodes[order[i]].tris;
      tri_offset[i + 1] = LeafBlock(mesh, tris.data(), static_cast<uint32_t>(tris.size()), scratch).words();
    }
  }, link_threads);
  Ropes().swap(rope);
  return_freed_memory();  // the ropes' pages, 24 bytes a node: the records and blocks come next
  for (size_t i = 0; i < leaves; ++i) {
    address[i + 1] = address[i] + cell::record_words(static_cast<uint32_t>(tree.nodes[order[i]].tris.size()), counts[i]);
    tri_offset[i + 1] += tri_offset[i];
  }
  if (address[leaves] >= kNoCell || tri_offset[leaves] >= 0xFFFFFFFFull)
    throw Error("octree too large for 32-bit addresses: lower --max-depth or raise --leaf-size");

  // Pass 2: the records, with neighbor addresses; the triangles and boxes beside them. Every
  // word is written, so the arrays are sized without zeroing (large_array.h).
  uint32_t deepest = 0;
  for (uint32_t n : order) deepest = std::max(deepest, tree.nodes[n].level);
  out.key_level = deepest;
  OCTRACE_CHECK(deepest <= kMaxDepthLimit);  // the box code's 20 bits a coordinate, 5 of level
  out.cells.resize(address[leaves]);
  out.triangles.resize(tri_offset[leaves] + 1);
  out.triangles.back() = 0;  // the pad word of triangle_run.h
  out.leaf_count = static_cast<uint32_t>(leaves);
  parallel_for_workers(leaves, kGrain, [&](size_t begin, size_t end, unsigned worker) {
    const uint32_t* neighbor = neighbor_nodes[begin / kGrain].data();
    VertexNumbering& scratch = numberings[worker];
    for (size_t i = begin; i < end; ++i) {
      BuildNode& node = tree.nodes[order[i]];
      uint32_t* rec = out.cells.data() + address[i];
      rec[cell::kTriCount] = static_cast<uint32_t>(node.tris.size());
      rec[cell::kTriOffset] = static_cast<uint32_t>(tri_offset[i]);
      rec[cell::kLeafIndex] = static_cast<uint32_t>(i);
      rec[cell::kNeighborCounts] = counts[i] | node.level << cell::kLevelShift;
      cell::encode_box(node.x, node.y, node.z, rec + cell::kBoxCode);
      for (uint32_t j = 0, k = cell::total_neighbors(counts[i]); j < k; ++j)
        rec[cell::kHeaderWords + j] = static_cast<uint32_t>(address[leaf_of[*neighbor++]]);
      if (!node.tris.empty()) std::fill_n(rec + cell::slab_offset(counts[i]), cell::kSlabWords, 0u);  // derive_arrays() writes the slab
      LeafBlock(mesh, node.tris.data(), static_cast<uint32_t>(node.tris.size()), scratch).write(out.triangles.data() + tri_offset[i]);
      std::vector<uint32_t>().swap(node.tris);  // read for the last time: freed on both cores
    }
    std::vector<uint32_t>().swap(neighbor_nodes[begin / kGrain]);
  }, link_threads);
  std::vector<VertexNumbering>().swap(numberings);
  if (link_ms) *link_ms = ms_since(t0);

  // Paper §4.1, the cube map: each texel of a root face holds the leaf behind it, or kNoCell
  // where finer leaves share the texel (start_walk then locates the entry point exactly).
  t0 = Clock::now();
  uint32_t boundary_level = 0;
  for (uint32_t n : order) {
    const BuildNode& node = tree.nodes[n];
    const uint32_t last = (1u << node.level) - 1u;
    if (node.x == 0 || node.y == 0 || node.z == 0 || node.x == last || node.y == last || node.z == last)
      boundary_level = std::max(boundary_level, node.level);
  }
  out.map_level = std::min(boundary_level, map_level_cap);
  const uint32_t res = 1u << out.map_level;
  out.cube_map.assign(static_cast<size_t>(6) * res * res, kNoCell);
  parallel_for(6 * static_cast<size_t>(res), 16, [&](size_t begin, size_t end) {
    for (size_t row = begin; row < end; ++row) {
      const int face = static_cast<int>(row / res), a = face >> 1, b = (a + 1) % 3, c = (a + 2) % 3;
      const uint32_t uc = static_cast<uint32_t>(row % res);
      for (uint32_t ub = 0; ub < res; ++ub) {
        uint32_t q[3];
        q[a] = (face & 1) ? res - 1 : 0;
        q[b] = ub;
        q[c] = uc;
        const uint32_t m = tree.descend(out.map_level, q[0], q[1], q[2]);
        if (tree.nodes[m].leaf()) out.cube_map[(static_cast<size_t>(face) * res + uc) * res + ub] = static_cast<uint32_t>(address[leaf_of[m]]);
      }
    }
  }, threads);
  // The tree is spent: its nodes and lists (about 60 bytes a node and 4 a reference) go before
  // the derived arrays are made, which would otherwise raise the peak above the pass's.
  LargeArray<BuildNode>().swap(tree.nodes);
  out.derive_arrays();
  if (pack_ms) *pack_ms = ms_since(t0);
}

}  // namespace octrace
