// The .npy format (NumPy NEP 1): magic, version, a Python-literal header dict, raw data.
#include "octrace/npy.h"

#include <cstdint>
#include <cstring>

#include "octrace/file_io.h"
#include "octrace/error.h"

namespace octrace::io {

namespace {

std::string header_field(const std::string& header, const std::string& key) {
  const size_t k = header.find("'" + key + "'");
  if (k == std::string::npos) return {};
  size_t colon = header.find(':', k);
  if (colon == std::string::npos) return {};
  ++colon;
  while (colon < header.size() && header[colon] == ' ') ++colon;
  const char open = header[colon];
  const char close = open == '(' ? ')' : open == '[' ? ']' : open == '\'' ? '\'' : ',';
  const size_t end = header.find(close, colon + 1);
  if (end == std::string::npos) return {};
  return header.substr(colon, end - colon + (open == '(' || open == '[' || open == '\'' ? 1 : 0));
}

// Written with append: GCC 12 warns falsely (-Wrestrict, PR 105651) on "(" + std::to_string(n).
std::string tuple_text(size_t n, const char* tail) {
  std::string s = "(";
  s.append(std::to_string(n)).append(tail);
  return s;
}

std::string write_npy(const std::string& descr, const std::string& shape, const void* data, size_t bytes) {
  std::string dict = "{'descr': ";
  dict.append(descr).append(", 'fortran_order': False, 'shape': ").append(shape).append(", }");
  const size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  const auto len = static_cast<uint16_t>(dict.size());
  out.push_back(static_cast<char>(len & 0xFF));
  out.push_back(static_cast<char>(len >> 8));
  out += dict;
  out.append(static_cast<const char*>(data), bytes);
  return out;
}

/// A .npy file's header, checked: the array's dtype, order and shape, and where its data begin.
struct NpyArray {
  std::string descr;          ///< e.g. '<f4', quotes included
  bool fortran = false;
  std::vector<size_t> shape;  ///< empty for a scalar
  const char* data = nullptr;
  size_t data_bytes = 0;
};

NpyArray parse_npy(const std::string& path, const std::string& bytes) {
  auto fail = [&](const std::string& what) -> void { throw Error(path + ": " + what); };
  if (bytes.size() < 10 || std::memcmp(bytes.data(), "\x93NUMPY", 6) != 0) fail("not a .npy file (bad magic)");
  const int major = static_cast<unsigned char>(bytes[6]);
  size_t header_len = 0, offset = 0;
  if (major == 1) {
    header_len = static_cast<unsigned char>(bytes[8]) | static_cast<unsigned char>(bytes[9]) << 8;
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) fail("truncated .npy header");
    uint32_t n;
    std::memcpy(&n, bytes.data() + 8, 4);
    header_len = n;
    offset = 12;
  } else {
    fail("unsupported .npy version " + std::to_string(major));
  }
  if (header_len > bytes.size() - offset) fail("truncated .npy header");
  const std::string header = bytes.substr(offset, header_len);
  NpyArray a;
  a.descr = header_field(header, "descr");
  const std::string order = header_field(header, "fortran_order");
  a.fortran = order.find("True") != std::string::npos;
  if (!a.fortran && order.find("False") == std::string::npos) fail("no fortran_order in the header");
  // The shape reads "(N, M)", "(N,)" or "()": numbers, each but the last followed by a comma.
  const std::string shape = header_field(header, "shape");
  bool ok = !shape.empty() && shape.front() == '(' && shape.back() == ')';
  std::string digits;
  auto take = [&] {
    if (digits.size() > 15) fail("absurd size in shape " + shape);
    a.shape.push_back(std::stoull(digits));
    digits.clear();
  };
  for (size_t i = 1; ok && i + 1 < shape.size(); ++i) {
    const char c = shape[i];
    if (c >= '0' && c <= '9') digits += c;
    else if (c == ',' && !digits.empty()) take();
    else ok = c == ' ';
  }
  if (ok && !digits.empty()) take();
  if (!ok) fail("unreadable shape " + shape + " in the header");
  a.data = bytes.data() + offset + header_len;
  a.data_bytes = bytes.size() - offset - header_len;
  return a;
}

/// Whether the array holds exactly `count` elements of `width` bytes (no overflow: sizes are
/// below 10^15 each, and checked as a quotient).
bool holds(const NpyArray& a, size_t count, size_t width) { return a.data_bytes % width == 0 && a.data_bytes / width == count; }

std::string shape_text(const NpyArray& a) {
  std::string s = "(";
  for (size_t i = 0; i < a.shape.size(); ++i) s.append(i ? ", " : "").append(std::to_string(a.shape[i]));
  return s + (a.shape.size() == 1 ? ",)" : ")");
}

}  // namespace

std::vector<Ray> read_rays_npy(const std::string& path, std::string* converted) {
  return parse_rays_npy(path, read_file_bytes(path), converted);
}

std::vector<Ray> parse_rays_npy(const std::string& path, const std::string& bytes, std::string* converted) {
  if (converted) converted->clear();
  auto fail = [&](const std::string& what) -> void { throw Error(path + ": " + what); };
  const NpyArray a = parse_npy(path, bytes);
  const bool doubles = a.descr == "'<f8'", fortran = a.fortran;
  if (a.descr != "'<f4'" && !doubles)
    fail("rays must be float32 or float64, little-endian ('<f4', '<f8'), found dtype " + (a.descr.empty() ? "?" : a.descr));
  if (a.shape.size() != 2 || (a.shape[1] != 8 && a.shape[1] != 6))
    fail("rays must have shape (N, 8): ox oy oz tmin dx dy dz tmax, or (N, 6): ox oy oz dx dy dz; found shape " + shape_text(a));
  const size_t n = a.shape[0], columns = a.shape[1], width = doubles ? 8 : 4;
  if (n > (size_t{1} << 50) || !holds(a, n * columns, width))
    fail("shape " + shape_text(a) + " needs " + std::to_string(n * columns * width) + " data bytes, file has " + std::to_string(a.data_bytes));
  std::vector<Ray> rays(n);
  if (n == 0) return rays;
  const char* p = a.data;
  if (!doubles && !fortran && columns == 8) {
    std::memcpy(rays.data(), p, n * sizeof(Ray));
    return rays;
  }
  // Element (i, j) of a C array is at i * columns + j, of a Fortran array at j * n + i.
  auto element = [&](size_t i, size_t j) {
    const size_t k = fortran ? j * n + i : i * columns + j;
    if (doubles) {
      double x;
      std::memcpy(&x, p + 8 * k, 8);
      return static_cast<float>(x);
    }
    float x;
    std::memcpy(&x, p + 4 * k, 4);
    return x;
  };
  // (N, 6) rays have the whole line: tmin = 0, tmax = inf.
  static constexpr int kFrom6[8] = {0, 1, 2, -1, 3, 4, 5, -2};
  for (size_t i = 0; i < n; ++i) {
    float* r = &rays[i].org.x;
    for (size_t j = 0; j < 8; ++j) {
      const int from = columns == 8 ? static_cast<int>(j) : kFrom6[j];
      r[j] = from >= 0 ? element(i, static_cast<size_t>(from)) : from == -1 ? 0.0f : kInf;
    }
  }
  if (converted) {
    std::string what = doubles ? "float64 rounded to float32" : "";
    if (fortran) what += std::string(what.empty() ? "" : ", ") + "Fortran order read as rows";
    if (columns == 6) what += std::string(what.empty() ? "" : ", ") + "(N, 6) read with tmin = 0, tmax = inf";
    *converted = what;
  }
  return rays;
}

std::vector<int32_t> read_prims_npy(const std::string& path, size_t count, size_t triangles) {
  return parse_prims_npy(path, read_file_bytes(path), count, triangles);
}

std::vector<int32_t> parse_prims_npy(const std::string& path, const std::string& bytes, size_t count, size_t triangles) {
  auto fail = [&](const std::string& what) -> void { throw Error(path + ": " + what); };
  const NpyArray a = parse_npy(path, bytes);
  const bool wide = a.descr == "'<i8'";
  if (a.descr != "'<i4'" && !wide) fail("triangle indices must be int32 or int64, little-endian ('<i4', '<i8'), found dtype " + (a.descr.empty() ? "?" : a.descr));
  if (a.shape.size() != 1 || a.shape[0] != count) fail("needs shape (" + std::to_string(count) + ",), one per ray; found shape " + shape_text(a));
  if (!holds(a, count, wide ? 8 : 4)) fail("shape " + shape_text(a) + " but " + std::to_string(a.data_bytes) + " data bytes");
  std::vector<int32_t> prims(count);
  for (size_t i = 0; i < count; ++i) {
    int64_t x;
    if (wide) {
      std::memcpy(&x, a.data + 8 * i, 8);
    } else {
      int32_t y;
      std::memcpy(&y, a.data + 4 * i, 4);
      x = y;
    }
    if (x < -1 || x >= static_cast<int64_t>(triangles))
      fail("entry " + std::to_string(i) + " is " + std::to_string(x) + ": a triangle index below " + std::to_string(triangles) + ", or -1 for none");
    prims[i] = static_cast<int32_t>(x);
  }
  return prims;
}

void write_hits_npy(const std::string& path, const std::vector<Hit>& hits, const HitFields& fields) {
  std::string descr = "[('t', '<f4'), ('prim', '<i4'), ('u', '<f4'), ('v', '<f4')";
  if (!fields.normals && !fields.faces) {
    write_file_atomic(path, write_npy(descr + "]", tuple_text(hits.size(), ",)"), hits.data(), hits.size() * sizeof(Hit)));
    return;
  }
  if (fields.normals) descr += ", ('nx', '<f4'), ('ny', '<f4'), ('nz', '<f4')";
  if (fields.faces) descr += ", ('face', '<i4')";
  const size_t record = sizeof(Hit) + (fields.normals ? sizeof(Vec3) : 0) + (fields.faces ? sizeof(int32_t) : 0);
  std::string data(hits.size() * record, '\0');
  for (size_t i = 0; i < hits.size(); ++i) {
    char* p = data.data() + i * record;
    std::memcpy(p, &hits[i], sizeof(Hit));
    p += sizeof(Hit);
    if (fields.normals) std::memcpy(p, &(*fields.normals)[i], sizeof(Vec3)), p += sizeof(Vec3);
    if (fields.faces) std::memcpy(p, &(*fields.faces)[i], sizeof(int32_t));
  }
  write_file_atomic(path, write_npy(descr + "]", tuple_text(hits.size(), ",)"), data.data(), data.size()));
}

void write_rays_npy(const std::string& path, const std::vector<Ray>& rays) {
  write_file_atomic(path, write_npy("'<f4'", tuple_text(rays.size(), ", 8)"), rays.data(), rays.size() * sizeof(Ray)));
}

}  // namespace octrace::io
