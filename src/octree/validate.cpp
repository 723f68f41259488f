#include "validate.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "../cpu/parallel.h"

#include "octree_access.h"
#include "octrace/error.h"

namespace octrace {

namespace {

struct Cell {
  uint32_t level;
  uint32_t q[3];  ///< integer coordinates at `level`
};

/// check(k) for every k < n, on every core. A failure is looked for again in order, so the
/// message names the first bad item whichever thread met one: the same file gives the same
/// message every time.
void check_all(size_t n, const std::function<void(size_t)>& check) {
  try {
    parallel_for(n, 4096, [&](size_t begin, size_t end) {
      for (size_t k = begin; k < end; ++k) check(k);
    });
  } catch (const Error&) {
    for (size_t k = 0; k < n; ++k) check(k);
    throw;
  }
}

/// What is wrong with the triangle block of n references at word `first` (triangle_run.h),
/// or null: it must lie inside the array before its pad word, name triangles of the mesh, and
/// its corners name its own vertices.
const char* leaf_block_fault(const OctreeData& o, uint32_t first, uint32_t n) {
  if (n == 0) return nullptr;
  const uint64_t size = o.triangles.size();  // the last word is the pad
  if (size == 0 || first + 1ull + n >= size) return "is out of bounds";
  const uint32_t* block = o.triangles.data() + first;
  const bool wide = block[0] & leaf_block::kWideLeaf;
  const uint32_t v = block[0] & ~leaf_block::kWideLeaf;
  if (wide ? v != 3ull * n : v == 0 || v > leaf_block::kMaxVertices) return "has a wrong vertex count";
  if (first + leaf_block::words(n, v, wide) >= size) return "is out of bounds";
  bool bad_prim = false, bad_corner = false;
  for (uint32_t i = 0; i < n; ++i) bad_prim |= block[1 + i] >= o.source_triangles;
  if (!wide)
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t c = block[1 + n + i];
      for (int k = 0; k < 3; ++k) bad_corner |= ((c >> (leaf_block::kCornerBits * k)) & leaf_block::kCornerMask) >= v;
      bad_corner |= (c >> (3 * leaf_block::kCornerBits)) != 0;
    }
  if (bad_prim) return "names a triangle beyond the mesh's";
  if (bad_corner) return "has a corner beyond its vertices";
  return nullptr;
}

}  // namespace

/// Every check of validate_octree(). `start` and `keys` receive each leaf's record address and
/// Morton key as the checks find them. `derive`, when given, derives the rest and says whether
/// every triangle vertex lay inside the root (the loader's derivation tests it in its own
/// pass); without it, or when it says not, every vertex is looked at and the first outside is
/// named.
void check_octree(const OctreeData& o, const std::string& name, LargeArray<uint32_t>& start, LargeArray<uint64_t>& keys,
                  const std::function<bool()>& derive) {
  auto fail = [&](const std::string& what) -> void { throw Error(name + ": invalid octree: " + what); };
  if (!is_finite(o.root_lo) || !(o.root_size > 0.0f) || !is_finite_f(o.root_size)) fail("bad root frame");
  const size_t leaves = o.leaf_count;
  if (leaves == 0) fail("no leaves");

  // Records: contiguous, in leaf order, counts of 0, 1 or 4, triangle ranges in bounds. Where
  // each record starts is a chain (each one's size gives the next one's address), followed on
  // one core; the records it reaches are then checked on every core, in order when one fails.
  start.resize(leaves);
  size_t address = 0, reached = 0;
  for (; reached < leaves && address + cell::kHeaderWords <= o.cells.size(); ++reached) {
    start[reached] = static_cast<uint32_t>(address);
    address += cell::record_words(o.cells[address + cell::kTriCount], o.cells[address + cell::kNeighborCounts] & 0xFFFFFFu);
  }
  check_all(reached, [&](size_t k) {
    const uint32_t* rec = o.cells.data() + start[k];
    if (rec[cell::kLeafIndex] != k) fail("leaf " + std::to_string(k) + " record has index " + std::to_string(rec[cell::kLeafIndex]));
    const uint32_t counts = rec[cell::kNeighborCounts];
    if (counts >> (cell::kLevelShift + cell::kLevelBits) || rec[cell::kBoxCode + 1] >> cell::kCodeHighBits) fail("leaf " + std::to_string(k) + " neighbor counts or box code have stray bits");
    for (int f = 0; f < 6; ++f) {
      const uint32_t n = cell::neighbor_count(counts, f);
      if (n != 0 && n != 1 && n != 4 && n != 16) fail("leaf " + std::to_string(k) + " has " + std::to_string(n) + " neighbors on face " + std::to_string(f));
    }
    if (const char* fault = leaf_block_fault(o, rec[cell::kTriOffset], rec[cell::kTriCount]))
      fail("leaf " + std::to_string(k) + ": triangle block at word " + std::to_string(rec[cell::kTriOffset]) + " " + fault);
  });
  if (reached < leaves) fail("leaf " + std::to_string(reached) + " record past the end of cells");
  if (address != o.cells.size()) fail("cells array has " + std::to_string(o.cells.size() - std::min(address, o.cells.size())) + " stray words");

  // Boxes (each record's level and coordinates, cell::kBoxCode): cells no deeper than the
  // deepest level that tile the root exactly, in Morton order. Each is read on every core, and
  // the order checked after it on one, leaf by leaf, so the first fault is named.
  std::vector<Cell> cells(leaves);
  const uint32_t K = o.key_level;
  keys.resize(leaves);
  enum BoxFault : uint8_t { kBoxOk, kTooDeep, kOffGrid };
  std::vector<uint8_t> box_fault(leaves);
  parallel_for(leaves, 4096, [&](size_t begin, size_t end) {
    for (size_t k = begin; k < end; ++k) {
      const uint32_t* rec = o.cells.data() + start[k];
      Cell& c = cells[k];
      c.level = cell::level_of(rec[cell::kNeighborCounts]);
      cell::box_coordinates(rec[cell::kBoxCode], rec[cell::kBoxCode + 1], c.q);
      box_fault[k] = c.level > K ? kTooDeep : kBoxOk;
      for (int a = 0; a < 3 && box_fault[k] == kBoxOk; ++a)
        if (c.q[a] >> c.level) box_fault[k] = kOffGrid;
      if (box_fault[k] != kBoxOk) continue;
      keys[k] = cell_key(c.q, c.level, K);
    }
  });
  uint64_t next_key = 0;
  for (size_t k = 0; k < leaves; ++k) {
    if (box_fault[k] == kTooDeep) fail("leaf " + std::to_string(k) + " is at level " + std::to_string(cells[k].level) + ", deeper than the octree's deepest, " + std::to_string(K));
    if (box_fault[k] == kOffGrid) fail("leaf " + std::to_string(k) + " box is off the grid");
    if (keys[k] != next_key) fail("leaves do not tile the root in Morton order at leaf " + std::to_string(k));
    next_key += 1ull << (3 * (K - cells[k].level));
  }
  if (next_key != 1ull << (3 * K)) fail("leaves do not cover the root");

  // Triangles: finite, and inside the root, which the build makes enclose them all (the
  // derived bounds, k-DOP and bounds map below are computed from them). Their blocks' bounds,
  // mesh indices and corners were checked with the records.
  // A vertex must be inside the root: local_coordinate() in [0, 1], that is its offset from
  // the root's corner, exact in double, in [0, size] (NaN and inf are not). The loader's
  // derivation tests it as it moves each run to the local frame, in the same pass, and only a
  // failure looks for its place; without a derivation every vertex is looked at here.
  if (!derive || !derive()) {
    check_all(leaves, [&](size_t k) {
      const uint32_t* rec = o.cells.data() + start[k];
      const TriangleRun run = triangle_run(o.triangles.data(), rec[cell::kTriOffset], rec[cell::kTriCount]);
      for (uint32_t i = 0; i < run.n; ++i)
        for (int c = 0; c < 9; ++c) {
          const std::string where = "leaf " + std::to_string(k) + ": triangle " + std::to_string(i) + " of its block";
          const double offset = static_cast<double>(run.coordinate(c, i)) - o.root_lo[c % 3];
          if (!is_finite_f(run.coordinate(c, i))) fail(where + " has a coordinate that is not finite");
          if (!(offset >= 0.0 && offset <= o.root_size)) fail(where + " has a vertex outside the root");
        }
    });
    if (derive) fail("a triangle vertex lies outside the root");
  }

  // Every record begins with its leaf's index (checked above), so an address is a record's
  // when the index it holds names a leaf that starts there.
  auto leaf_at = [&](uint32_t addr) -> int64_t {
    if (static_cast<uint64_t>(addr) + cell::kLeafIndex >= o.cells.size()) return -1;
    const uint32_t m = o.cells[addr + cell::kLeafIndex];
    return m < leaves && start[m] == addr ? static_cast<int64_t>(m) : -1;
  };

  // Links: adjacency, the 4:1 balance, quadrant order and symmetry.
  check_all(leaves, [&](size_t k) {
    const uint32_t* rec = o.cells.data() + start[k];
    const uint32_t counts = rec[cell::kNeighborCounts];
    const Cell& c = cells[k];
    for (int f = 0; f < 6; ++f) {
      const int a = f >> 1, b = (a + 1) % 3, cc = (a + 2) % 3, up = f & 1;
      const uint32_t n = cell::neighbor_count(counts, f);
      const bool on_boundary = up ? c.q[a] + 1 == (1u << c.level) : c.q[a] == 0;
      auto where = [&] { return "leaf " + std::to_string(k) + " face " + std::to_string(f); };  // for messages only
      if (on_boundary != (n == 0)) fail(where() + ": neighbor count " + std::to_string(n) + " disagrees with the root boundary");
      for (uint32_t j = 0; j < n; ++j) {
        const int64_t m = leaf_at(rec[cell::kHeaderWords + cell::neighbor_offset(counts, f) + j]);
        if (m < 0) fail(where() + ": neighbor address is not a leaf record");
        const Cell& d = cells[m];
        const bool ok_level = n == 1    ? d.level <= c.level && d.level + cell::kMaxLevelStep >= c.level
                              : n == 4 ? d.level == c.level + 1
                                       : d.level == c.level + 1 || d.level == c.level + 2;
        if (!ok_level) fail(where() + ": neighbor level breaks the 4:1 constraint");
        // Compare at the finer of the two levels.
        const uint32_t L = std::max(c.level, d.level), sc = L - c.level, sd = L - d.level;
        const int64_t c_lo_a = int64_t(c.q[a]) << sc, c_hi_a = (int64_t(c.q[a]) + 1) << sc;
        const int64_t d_lo_a = int64_t(d.q[a]) << sd, d_hi_a = (int64_t(d.q[a]) + 1) << sd;
        if (up ? d_lo_a != c_hi_a : d_hi_a != c_lo_a) fail(where() + ": neighbor is not across that face");
        for (int e : {b, cc}) {
          const int64_t clo = int64_t(c.q[e]) << sc, chi = (int64_t(c.q[e]) + 1) << sc;
          const int64_t dlo = int64_t(d.q[e]) << sd, dhi = (int64_t(d.q[e]) + 1) << sd;
          if (n == 1 ? !(dlo <= clo && chi <= dhi) : !(clo <= dlo && dhi <= chi)) fail(where() + ": neighbor does not cover that face");
        }
        if (n == 4) {
          const uint32_t quadrant = (d.q[b] & 1) | (d.q[cc] & 1) << 1;
          if (quadrant != j) fail(where() + ": neighbors out of quadrant order");
        }
        if (n == 16) {  // entry 4q + s covers sub-quadrant s of quadrant q, two levels down
          const uint32_t q = j >> 2, sub = j & 3, down = c.level + 2 - d.level;
          const uint32_t eb = (c.q[b] << 2) + 2 * (q & 1) + (sub & 1), ec = (c.q[cc] << 2) + 2 * (q >> 1) + (sub >> 1);
          if (eb >> down != d.q[b] || ec >> down != d.q[cc]) fail(where() + ": neighbors out of quadrant order");
        }
        // Symmetry: the neighbor links back across the opposite face.
        const uint32_t* back = o.cells.data() + start[m];
        const int g = f ^ 1;
        const uint32_t bn = cell::neighbor_count(back[cell::kNeighborCounts], g);
        bool found = false;
        for (uint32_t i = 0; i < bn; ++i)
          found |= back[cell::kHeaderWords + cell::neighbor_offset(back[cell::kNeighborCounts], g) + i] == start[k];
        if (!found) fail(where() + ": link is not symmetric");
      }
    }
  });

  // Cube map: each entry is a boundary leaf on that face covering the texel, or kNoCell.
  const uint32_t res = 1u << o.map_level;
  check_all(o.cube_map.size(), [&](size_t e) {
    if (o.cube_map[e] == kNoCell) return;
    const int64_t m = leaf_at(o.cube_map[e]);
    if (m < 0) fail("cube map entry " + std::to_string(e) + " is not a leaf record");
    const int f = static_cast<int>(e / (static_cast<size_t>(res) * res)), a = f >> 1, b = (a + 1) % 3, cc = (a + 2) % 3;
    const uint32_t ub = static_cast<uint32_t>(e % res), uc = static_cast<uint32_t>((e / res) % res);
    const Cell& d = cells[m];
    const bool on_face = (f & 1) ? d.q[a] + 1 == (1u << d.level) : d.q[a] == 0;
    const bool covers = d.level <= o.map_level && (ub >> (o.map_level - d.level)) == d.q[b] && (uc >> (o.map_level - d.level)) == d.q[cc];
    if (!on_face || !covers) fail("cube map entry " + std::to_string(e) + " points to a leaf away from its texel");
  });
}

void validate_octree(const Octree& octree, const std::string& name) {
  LargeArray<uint32_t> start;
  LargeArray<uint64_t> keys;
  check_octree(OctreeAccess::data(octree), name, start, keys, nullptr);
}

void validate_and_derive(OctreeData& o, const std::string& name) {
  check_octree(o, name, o.leaf_cells, o.leaf_keys, [&] { return o.derive_from_index(); });
}

}  // namespace octrace
