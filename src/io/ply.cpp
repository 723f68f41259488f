// PLY reader (Turk 1994 format): ASCII and binary, either byte order, any scalar types.
// Hand-written rather than taken from a library: Debian ships no PLY library, assimp's reader
// does not report where a file is broken and sizes its arrays from header counts alone. This
// one checks every count against the bytes that remain before allocating, and every error
// names the file and the line (ASCII) or byte offset (binary).
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "octrace/file_io.h"
#include "octrace/error.h"
#include "octrace/mesh.h"

namespace octrace {

namespace {

enum class Type { I8, U8, I16, U16, I32, U32, F32, F64 };
enum class Format { Ascii, BinaryLE, BinaryBE };

size_t type_size(Type t) {
  switch (t) {
    case Type::I8: case Type::U8: return 1;
    case Type::I16: case Type::U16: return 2;
    case Type::I32: case Type::U32: case Type::F32: return 4;
    case Type::F64: return 8;
  }
  return 0;
}

bool parse_type(const std::string& s, Type& t) {
  static const struct { const char* name; Type type; } names[] = {
      {"char", Type::I8},    {"int8", Type::I8},     {"uchar", Type::U8},   {"uint8", Type::U8},
      {"short", Type::I16},  {"int16", Type::I16},   {"ushort", Type::U16}, {"uint16", Type::U16},
      {"int", Type::I32},    {"int32", Type::I32},   {"uint", Type::U32},   {"uint32", Type::U32},
      {"float", Type::F32},  {"float32", Type::F32}, {"double", Type::F64}, {"float64", Type::F64}};
  for (const auto& n : names)
    if (s == n.name) { t = n.type; return true; }
  return false;
}

struct Property {
  std::string name;
  Type type = Type::F32;
  bool list = false;
  Type count_type = Type::U8;
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> props;
};

/// Cursor over the body of the file; knows where it is for error messages.
class Body {
 public:
  Body(const std::string& path, const std::string& bytes, size_t start, size_t line, Format fmt)
      : path_(path), bytes_(bytes), pos_(start), line_(line), fmt_(fmt) {}

  size_t remaining() const { return bytes_.size() - pos_; }
  Format format() const { return fmt_; }

  std::string where() const {
    return fmt_ == Format::Ascii ? "line " + std::to_string(line_) : "byte " + std::to_string(pos_);
  }
  [[noreturn]] void fail(const std::string& what) const { throw Error(path_ + ": " + where() + ": " + what); }

  double read(Type t) { return fmt_ == Format::Ascii ? read_ascii() : read_binary(t); }

  /// Reads a value that must be a whole number in [0, max].
  uint64_t read_index(Type t, uint64_t max, const char* what) {
    const double v = read(t);
    // Range first: casting a double beyond 2^64 to an integer is undefined (found by fuzzing).
    if (!(v >= 0.0) || !(v < 18446744073709551616.0) || v != std::floor(v) || static_cast<uint64_t>(v) > max)
      fail(std::string("invalid ") + what + " " + format_number(v));
    return static_cast<uint64_t>(v);
  }

  /// Reads a list length and checks that so many items can still be in the file.
  uint64_t read_list_length(const Property& p) {
    const uint64_t n = read_index(p.count_type, std::numeric_limits<uint32_t>::max(), "list length");
    const size_t item = fmt_ == Format::Ascii ? 2 : type_size(p.type);
    if (n > remaining() / item) fail("a list of " + std::to_string(n) + " items runs past the end of the file");
    return n;
  }

  /// An ASCII record is one line: move to the next so a short record is caught where it is.
  void end_record() {
    if (fmt_ != Format::Ascii) return;
    while (pos_ < bytes_.size() && (bytes_[pos_] == ' ' || bytes_[pos_] == '\t' || bytes_[pos_] == '\r')) ++pos_;
    if (pos_ < bytes_.size() && bytes_[pos_] != '\n') fail("extra values at the end of the record");
    if (pos_ < bytes_.size()) { ++pos_; ++line_; }
  }

 private:
  static std::string format_number(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }

  double read_ascii() {
    while (pos_ < bytes_.size() && (bytes_[pos_] == ' ' || bytes_[pos_] == '\t' || bytes_[pos_] == '\r')) ++pos_;
    if (pos_ >= bytes_.size()) fail("unexpected end of file");
    if (bytes_[pos_] == '\n') fail("record ends too early");
    const char* begin = bytes_.c_str() + pos_;
    char* end = nullptr;
    const double v = std::strtod(begin, &end);
    if (end == begin) fail("not a number: '" + std::string(begin, std::min<size_t>(16, std::strcspn(begin, " \t\r\n"))) + "'");
    pos_ += static_cast<size_t>(end - begin);
    return v;
  }

  double read_binary(Type t) {
    const size_t n = type_size(t);
    if (remaining() < n) fail("unexpected end of file");
    unsigned char b[8];
    std::memcpy(b, bytes_.data() + pos_, n);
    if (fmt_ == Format::BinaryBE)
      for (size_t i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
    pos_ += n;
    switch (t) {
      case Type::I8: { int8_t v; std::memcpy(&v, b, 1); return v; }
      case Type::U8: return b[0];
      case Type::I16: { int16_t v; std::memcpy(&v, b, 2); return v; }
      case Type::U16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
      case Type::I32: { int32_t v; std::memcpy(&v, b, 4); return v; }
      case Type::U32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
      case Type::F32: { float v; std::memcpy(&v, b, 4); return v; }
      case Type::F64: { double v; std::memcpy(&v, b, 8); return v; }
    }
    return 0.0;
  }

  const std::string& path_;
  const std::string& bytes_;
  size_t pos_;
  size_t line_;
  Format fmt_;
};

struct Header {
  Format format = Format::Ascii;
  std::vector<Element> elements;
  size_t body_start = 0;
  size_t body_line = 0;
};

Header parse_header(const std::string& path, const std::string& bytes) {
  Header h;
  size_t pos = 0, line = 0;
  bool have_format = false;
  if (bytes.compare(0, 4, "ply\n") != 0 && bytes.compare(0, 5, "ply\r\n") != 0)
    throw Error(path + ": not a PLY file (no 'ply' magic line)");
  auto fail = [&](const std::string& what) -> void {
    throw Error(path + ": line " + std::to_string(line) + ": " + what);
  };
  for (;;) {
    if (pos >= bytes.size()) fail("header has no end_header line");
    const size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) fail("header has no end_header line");
    std::string text = bytes.substr(pos, eol - pos);
    if (!text.empty() && text.back() == '\r') text.pop_back();
    pos = eol + 1;
    ++line;
    std::istringstream in(text);
    std::string word;
    in >> word;
    if (line == 1) {
      if (word != "ply") throw Error(path + ": not a PLY file (no 'ply' magic line)");
      continue;
    }
    if (word.empty() || word == "comment" || word == "obj_info") continue;
    if (word == "format") {
      std::string fmt, version;
      in >> fmt >> version;
      if (fmt == "ascii") h.format = Format::Ascii;
      else if (fmt == "binary_little_endian") h.format = Format::BinaryLE;
      else if (fmt == "binary_big_endian") h.format = Format::BinaryBE;
      else fail("unknown format '" + fmt + "'");
      if (version != "1.0") fail("unsupported PLY version '" + version + "'");
      have_format = true;
    } else if (word == "element") {
      Element e;
      std::string count;
      in >> e.name >> count;
      if (e.name.empty() || count.empty() || count.find_first_not_of("0123456789") != std::string::npos ||
          count.size() > 19)
        fail("malformed element line '" + text + "'");
      e.count = std::stoull(count);
      h.elements.push_back(e);
    } else if (word == "property") {
      if (h.elements.empty()) fail("property before any element");
      Property p;
      std::string type;
      in >> type;
      if (type == "list") {
        std::string count_type, item_type;
        in >> count_type >> item_type;
        p.list = true;
        if (!parse_type(count_type, p.count_type) || !parse_type(item_type, p.type))
          fail("unknown type in '" + text + "'");
        if (p.count_type == Type::F32 || p.count_type == Type::F64) fail("list count must be an integer type");
      } else if (!parse_type(type, p.type)) {
        fail("unknown property type '" + type + "'");
      }
      in >> p.name;
      if (p.name.empty()) fail("property without a name");
      h.elements.back().props.push_back(p);
    } else if (word == "end_header") {
      if (!have_format) fail("header has no format line");
      h.body_start = pos;
      h.body_line = line + 1;
      return h;
    } else {
      fail("unknown header keyword '" + word + "'");
    }
  }
}

int find_property(const Element& e, std::initializer_list<const char*> names) {
  for (size_t i = 0; i < e.props.size(); ++i)
    for (const char* n : names)
      if (e.props[i].name == n) return static_cast<int>(i);
  return -1;
}

/// Fewest bytes one record can take: bounds a header count by the file's real size.
size_t min_record_bytes(const Element& e, Format fmt) {
  size_t n = 0;
  for (const auto& p : e.props) n += fmt == Format::Ascii ? 2 : type_size(p.list ? p.count_type : p.type);
  return n == 0 ? 1 : n;
}

}  // namespace

Mesh load_ply(const std::string& path) { return parse_ply(path, io::read_file_bytes(path)); }

Mesh parse_ply(const std::string& path, const std::string& bytes) {
  const Header h = parse_header(path, bytes);
  Body body(path, bytes, h.body_start, h.body_line, h.format);
  Mesh mesh;
  mesh.name = path;
  uint64_t declared_vertices = 0;
  bool have_vertices = false;
  for (const auto& e : h.elements)
    if (e.name == "vertex") { declared_vertices = e.count; have_vertices = true; }
  if (declared_vertices > std::numeric_limits<uint32_t>::max())
    throw Error(path + ": header declares " + std::to_string(declared_vertices) + " vertices, more than 2^32");

  for (const auto& e : h.elements) {
    const size_t min_bytes = min_record_bytes(e, h.format);
    if (e.count > body.remaining() / min_bytes)
      body.fail("header declares " + std::to_string(e.count) + " '" + e.name + "' records, but only " +
                std::to_string(body.remaining()) + " bytes remain (truncated file or absurd count)");
    if (e.name == "vertex") {
      const int ix = find_property(e, {"x"}), iy = find_property(e, {"y"}), iz = find_property(e, {"z"});
      if (ix < 0 || iy < 0 || iz < 0) throw Error(path + ": vertex element lacks an x, y or z property");
      for (int k : {ix, iy, iz})
        if (e.props[k].list) throw Error(path + ": vertex coordinate '" + e.props[k].name + "' is a list");
      mesh.positions.resize(3 * e.count);
      for (uint64_t v = 0; v < e.count; ++v) {
        for (size_t k = 0; k < e.props.size(); ++k) {
          const auto& p = e.props[k];
          if (p.list) {
            const uint64_t n = body.read_list_length(p);
            for (uint64_t j = 0; j < n; ++j) body.read(p.type);
            continue;
          }
          const double value = body.read(p.type);
          const int ik = static_cast<int>(k);
          if (ik == ix) mesh.positions[3 * v] = static_cast<float>(value);
          else if (ik == iy) mesh.positions[3 * v + 1] = static_cast<float>(value);
          else if (ik == iz) mesh.positions[3 * v + 2] = static_cast<float>(value);
        }
        body.end_record();
      }
    } else if (e.name == "face") {
      const int iv = find_property(e, {"vertex_indices", "vertex_index"});
      if (iv < 0 || !e.props[iv].list) throw Error(path + ": face element lacks a vertex_indices list");
      if (!have_vertices && e.count > 0) throw Error(path + ": faces but no vertex element");
      mesh.indices.reserve(3 * e.count);
      std::vector<uint32_t> poly;
      for (uint64_t f = 0; f < e.count; ++f) {
        for (size_t k = 0; k < e.props.size(); ++k) {
          const auto& p = e.props[k];
          if (static_cast<int>(k) != iv) {
            const uint64_t n = p.list ? body.read_list_length(p) : 1;
            for (uint64_t j = 0; j < n; ++j) body.read(p.type);
            continue;
          }
          const uint64_t n = body.read_list_length(p);
          if (n < 3) body.fail("face " + std::to_string(f) + " has " + std::to_string(n) + " vertices (needs 3)");
          poly.resize(n);
          for (uint64_t j = 0; j < n; ++j) {
            const uint64_t idx = body.read_index(p.type, std::numeric_limits<uint64_t>::max(), "vertex index");
            if (idx >= declared_vertices)
              body.fail("face " + std::to_string(f) + " uses vertex " + std::to_string(idx) + ", but there are only " +
                        std::to_string(declared_vertices));
            poly[j] = static_cast<uint32_t>(idx);
          }
          const size_t first = mesh.triangle_count();
          for (uint64_t j = 1; j + 1 < n; ++j) {  // fan triangulation
            mesh.indices.push_back(poly[0]);
            mesh.indices.push_back(poly[j]);
            mesh.indices.push_back(poly[j + 1]);
          }
          if (mesh.indices.size() / 3 > static_cast<size_t>(std::numeric_limits<int32_t>::max()))
            body.fail("more than 2^31 triangles");
          mesh.note_face(static_cast<uint32_t>(f), first);
        }
        body.end_record();
      }
    } else {
      for (uint64_t r = 0; r < e.count; ++r) {
        for (const auto& p : e.props) {
          const uint64_t n = p.list ? body.read_list_length(p) : 1;
          for (uint64_t j = 0; j < n; ++j) body.read(p.type);
        }
        body.end_record();
      }
    }
  }
  return mesh;
}

}  // namespace octrace
