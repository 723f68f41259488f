// The `.oct` file: a fixed header (magic, version, sizes, frame, build statistics, checksums of
// the header and of each array: file_checksum.h) followed by the paper's arrays (the cells,
// each record with its leaf's box; the triangles, as each leaf's block: triangle_run.h; the
// cube map), little-endian.
// Loading trusts nothing: sizes are checked against the file's length before anything is
// allocated, checksums before anything is parsed, and then every record, address, box,
// neighbor and cube-map entry is validated (validate.cpp), so a corrupt file is rejected
// with a message instead of walking into a loop or out of bounds.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <functional>
#include <ostream>
#include <sstream>
#include <string>

#include "../cpu/parallel.h"
#include "octrace/file_io.h"
#include "octrace/error.h"
#include "octrace/octree.h"
#include "file_checksum.h"
#include "octree_access.h"
#include "validate.h"

namespace octrace {

namespace {

constexpr char kMagic[8] = {'O', 'C', 'T', 'R', 'A', 'C', 'E', '\x1a'};
// 1: triangles as 40-byte records (AoS). 2: the 2:1 balance. 3: the 4:1 balance (faces of 16
// neighbors). 4: XXH3 checksums instead of CRC-32 (three times faster to load). 5: the
// geometry table after the arrays (GeometryTable). 6: a block per leaf, its triangles over
// its shared vertices, instead of a copy of each triangle per reference (triangle_run.h). 7:
// each record holds its leaf's box (cell::kBoxCode, octree_view.h: the box array is gone)
// and, where the leaf has triangles, their slab (cell::kSlabWords: derived again at load,
// never trusted). A file older than 7 is refused with the command that rebuilds it.
constexpr uint32_t kVersion = 7, kOldestVersion = 7;

struct FileHeader {
  char magic[8];
  uint32_t version;
  uint32_t header_bytes;
  float root_lo[3];
  float root_size;
  uint32_t map_level, key_level, source_triangles, max_depth, leaf_size, reserved;
  uint64_t cell_words, triangle_words, leaf_count, map_entries;
  uint64_t leaves_unbalanced, skipped_triangles;
  double subdivide_ms, balance_ms, link_ms, pack_ms;
  uint64_t sum_cells, sum_triangles, unused_sum, unused_box_sum, sum_map;  ///< unused: 0 (the references' before version 6, the boxes' before 7)
  uint64_t sum_header;  ///< over every byte above
};
static_assert(sizeof(FileHeader) == 184, "the .oct header layout is part of the file format");

/// Version 5's last part: Octree::geometry_first (geometries entries) and Octree::faces
/// (face_entries: 0, or one per source triangle), each after this record.
struct GeometryTable {
  char magic[8];
  uint64_t geometries, face_entries;
  uint64_t sum_geometry_first, sum_faces;
  uint64_t sum_table;  ///< over every byte above
};
static_assert(sizeof(GeometryTable) == 48, "the .oct geometry table layout is part of the file format");
constexpr char kTableMagic[8] = {'G', 'E', 'O', 'M', 'E', 'T', 'R', 'Y'};

uint64_t header_sum(const FileHeader& h) { return file_checksum::of_piece(&h, offsetof(FileHeader, sum_header)); }

template <class T>
uint64_t sum_of(const LargeArray<T>& v) {
  return file_checksum::of_array(v.data(), v.size() * sizeof(T));
}

template <class T>
void append(std::ostream& out, const LargeArray<T>& v) {
  out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
}

/// Where a file's bytes come from: memory (parse_octree) or the file itself (load_octree,
/// which reads each array straight into place instead of copying the whole file first: half
/// the memory touched, a third of the Dragon's load time). `read` may be called from several
/// threads at once.
struct ByteSource {
  uint64_t size;
  std::function<void(uint64_t offset, void* out, size_t n)> read;  ///< [offset, offset + n) is inside
};

/// Reads `count` items at `pos` into `v`, a checksum piece at a time on every core, and
/// returns the checksum of the bytes read: each piece's taken as it arrives, while it is still
/// in the cache, so the checksum costs no second pass over the array.
template <class T>
uint64_t take(const ByteSource& src, uint64_t& pos, uint64_t count, LargeArray<T>& v) {
  using file_checksum::kPiece;
  v.resize(count);
  const uint64_t bytes = count * sizeof(T);
  std::vector<uint64_t> sums(file_checksum::piece_count(bytes));
  auto* out = reinterpret_cast<unsigned char*>(v.data());
  parallel_for(sums.size(), 1, [&](size_t begin, size_t end) {
    for (size_t k = begin; k < end; ++k) {
      const uint64_t at = k * kPiece, n = std::min(kPiece, bytes - at);
      src.read(pos + at, out + at, static_cast<size_t>(n));
      sums[k] = file_checksum::of_piece(out + at, static_cast<size_t>(n));
    }
  });
  pos += bytes;
  return file_checksum::of_pieces(sums);
}

Octree parse_source(const std::string& path, const ByteSource& src);

}  // namespace

namespace {

void write_octree(const Octree& octree, std::ostream& out) {
  const OctreeData& o = OctreeAccess::data(octree);
  FileHeader h{};
  std::memcpy(h.magic, kMagic, 8);
  h.version = kVersion;
  h.header_bytes = sizeof(FileHeader);
  for (int a = 0; a < 3; ++a) h.root_lo[a] = o.root_lo[a];
  h.root_size = o.root_size;
  h.map_level = o.map_level;
  h.key_level = o.key_level;
  h.source_triangles = o.source_triangles;
  h.max_depth = o.stats.max_depth;
  h.leaf_size = o.stats.leaf_size;
  h.cell_words = o.cells.size();
  h.triangle_words = o.triangles.size();
  h.leaf_count = o.leaf_count;
  h.map_entries = o.cube_map.size();
  h.leaves_unbalanced = o.stats.leaves_unbalanced;
  h.skipped_triangles = o.stats.skipped_triangles;
  h.subdivide_ms = o.stats.subdivide_ms;
  h.balance_ms = o.stats.balance_ms;
  h.link_ms = o.stats.link_ms;
  h.pack_ms = o.stats.pack_ms;
  h.sum_cells = sum_of(o.cells);
  h.sum_triangles = sum_of(o.triangles);
  h.sum_map = sum_of(o.cube_map);
  h.sum_header = header_sum(h);
  GeometryTable g{};
  std::memcpy(g.magic, kTableMagic, 8);
  g.geometries = o.geometry_first.size();
  g.face_entries = o.faces.size();
  g.sum_geometry_first = sum_of(o.geometry_first);
  g.sum_faces = sum_of(o.faces);
  g.sum_table = file_checksum::of_piece(&g, offsetof(GeometryTable, sum_table));
  out.write(reinterpret_cast<const char*>(&h), sizeof h);
  append(out, o.cells);
  append(out, o.triangles);
  append(out, o.cube_map);
  out.write(reinterpret_cast<const char*>(&g), sizeof g);
  append(out, o.geometry_first);
  append(out, o.faces);
}

}  // namespace

void save_octree(const Octree& o, const std::string& path) {
  // Streamed: the arrays are not copied into one buffer first (1.15 GB more at 10M triangles).
  io::write_file_atomic(path, [&](std::ostream& out) { write_octree(o, out); });
}

std::string octree_file_bytes(const Octree& o) {
  std::ostringstream out;
  write_octree(o, out);
  return std::move(out).str();
}

Octree load_octree(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error(path + ": cannot open: " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) throw Error(path + ": not a regular file");
  const auto size = static_cast<uint64_t>(st.st_size);
  io::check_budget(path, size);
  const ByteSource src{size, [&](uint64_t offset, void* out, size_t n) {
                         auto* p = static_cast<char*>(out);
                         while (n > 0) {  // pread: no shared file position, so threads may read at once
                           const ssize_t got = ::pread(fd, p, n, static_cast<off_t>(offset));
                           if (got <= 0) throw Error(path + ": read failed at byte " + std::to_string(offset) + (got < 0 ? std::string(": ") + std::strerror(errno) : ""));
                           p += got, offset += static_cast<uint64_t>(got), n -= static_cast<size_t>(got);
                         }
                       }};
  return parse_source(path, src);
}

Octree parse_octree(const std::string& path, const std::string& bytes) {
  const ByteSource src{bytes.size(), [&](uint64_t offset, void* out, size_t n) { std::memcpy(out, bytes.data() + offset, n); }};
  return parse_source(path, src);
}

namespace {

/// Reads and checks the geometry table at `pos`, the file's last bytes.
template <class Fail>
void read_geometry_table(const ByteSource& src, uint64_t& pos, uint32_t triangles, OctreeData& o, const Fail& fail) {
  GeometryTable g;
  src.read(pos, &g, sizeof g);
  pos += sizeof g;
  if (std::memcmp(g.magic, kTableMagic, 8) != 0 || file_checksum::of_piece(&g, offsetof(GeometryTable, sum_table)) != g.sum_table)
    fail("corrupt geometry table (checksum mismatch)");
  const uint64_t avail = src.size - pos;
  if (g.geometries > avail / 4 || g.face_entries > avail / 4 || 4 * (g.geometries + g.face_entries) != avail)
    fail("file is " + std::to_string(src.size) + " bytes, its geometry table describes " +
         std::to_string(pos + 4 * (g.geometries + g.face_entries)) + " (truncated or corrupt)");
  if (g.face_entries != 0 && g.face_entries != triangles)
    fail("corrupt geometry table (" + std::to_string(g.face_entries) + " faces for " + std::to_string(triangles) + " triangles)");
  if (take(src, pos, g.geometries, o.geometry_first) != g.sum_geometry_first) fail("corrupt geometry table (checksum mismatch)");
  if (take(src, pos, g.face_entries, o.faces) != g.sum_faces) fail("corrupt face array (checksum mismatch)");
  for (size_t i = 0; i < o.geometry_first.size(); ++i)
    if (o.geometry_first[i] >= triangles || (i == 0 ? o.geometry_first[i] != 0 : o.geometry_first[i] <= o.geometry_first[i - 1]))
      fail("corrupt geometry table (geometry " + std::to_string(i) + " starts at triangle " + std::to_string(o.geometry_first[i]) + ")");
}

Octree parse_source(const std::string& path, const ByteSource& src) {
  auto fail = [&](const std::string& what) -> void { throw Error(path + ": " + what); };
  FileHeader h;
  if (src.size < sizeof h) fail("not an .oct file (shorter than its header)");
  src.read(0, &h, sizeof h);
  if (std::memcmp(h.magic, kMagic, 8) != 0) fail("not an .oct file (bad magic)");
  if (h.version < kOldestVersion || h.version > kVersion)
    fail("file format version " + std::to_string(h.version) + ", this octrace reads " +
         (kOldestVersion == kVersion ? "version " + std::to_string(kVersion)
                                     : "versions " + std::to_string(kOldestVersion) + " to " + std::to_string(kVersion)) +
         ": rebuild it with `octrace build`");
  if (h.header_bytes != sizeof h) fail("corrupt header (header size " + std::to_string(h.header_bytes) + ")");
  if (header_sum(h) != h.sum_header) fail("corrupt header (checksum mismatch)");
  const uint64_t avail = src.size - sizeof h;
  constexpr int kArrays = 3;
  const uint64_t sizes[kArrays] = {h.cell_words, h.triangle_words, h.map_entries};
  const uint64_t item[kArrays] = {4, 4, 4};
  uint64_t need = 0;
  for (int k = 0; k < kArrays; ++k) {
    if (sizes[k] > avail / item[k]) fail("array sizes exceed the file's length (truncated or corrupt)");
    need += sizes[k] * item[k];
  }
  need += sizeof(GeometryTable);  // its arrays are checked once it is read
  if (need > avail)
    fail("file is " + std::to_string(src.size) + " bytes, its header describes " + std::to_string(need + sizeof h) +
         " (truncated or corrupt)");
  if (h.map_level > kMaxMapLevel || h.map_entries != 6ull << (2 * h.map_level)) fail("corrupt header (cube map size)");
  if (h.key_level > kMaxDepthLimit) fail("corrupt header (depth " + std::to_string(h.key_level) + ")");
  if (h.leaf_count == 0 || h.leaf_count >= 0xFFFFFFFFull || h.cell_words >= 0xFFFFFFFFull || h.triangle_words > 0xFFFFFFFFull)
    fail("corrupt header (counts)");
  // Every leaf has a record of at least kHeaderWords in the cells, whose size the file's
  // length bounds: so does the count the checks allocate by.
  if (h.leaf_count > h.cell_words / cell::kHeaderWords) fail("corrupt header (" + std::to_string(h.leaf_count) + " leaves in " + std::to_string(h.cell_words) + " cell words)");
  const char* names[kArrays] = {"cells", "triangles", "cube map"};
  const uint64_t sums[kArrays] = {h.sum_cells, h.sum_triangles, h.sum_map};
  // Each array is checked as soon as it is read, before the next is allocated.
  Octree octree;
  OctreeData& o = OctreeAccess::data(octree);
  uint64_t pos = sizeof h;
  auto check = [&](int k, uint64_t sum) {
    if (sum != sums[k]) fail(std::string("corrupt ") + names[k] + " array (checksum mismatch)");
  };
  check(0, take(src, pos, h.cell_words, o.cells));
  check(1, take(src, pos, h.triangle_words, o.triangles));
  check(2, take(src, pos, h.map_entries, o.cube_map));
  read_geometry_table(src, pos, h.source_triangles, o, fail);
  for (int a = 0; a < 3; ++a) o.root_lo[a] = h.root_lo[a];
  o.root_size = h.root_size;
  o.map_level = h.map_level;
  o.key_level = h.key_level;
  o.source_triangles = h.source_triangles;
  o.leaf_count = static_cast<uint32_t>(h.leaf_count);
  o.stats = {h.subdivide_ms, h.balance_ms, h.link_ms, h.pack_ms, h.leaves_unbalanced, h.skipped_triangles, h.max_depth, h.leaf_size};
  validate_and_derive(o, path);
  return octree;
}

}  // namespace

}  // namespace octrace
