// The .npy format (NumPy NEP 1): magic, version, a Python-literal header dict, raw data.
#include "npy.h"

#include <cstring>

#include "file_bytes.h"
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

}  // namespace

std::vector<Ray> read_rays_npy(const std::string& path) { return parse_rays_npy(path, read_file_bytes(path)); }

std::vector<Ray> parse_rays_npy(const std::string& path, const std::string& bytes) {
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
  const std::string descr = header_field(header, "descr");
  if (descr != "'<f4'") fail("rays must be float32 little-endian ('<f4'), found dtype " + (descr.empty() ? "?" : descr));
  if (header_field(header, "fortran_order").find("False") == std::string::npos) fail("rays must be C-ordered (fortran_order False)");
  const std::string shape = header_field(header, "shape");
  // The shape must read "(N, 8)", spaces allowed around the numbers.
  std::string digits[2];
  int field = -1;
  bool ok = !shape.empty() && shape.front() == '(' && shape.back() == ')';
  for (size_t i = 1; ok && i + 1 < shape.size(); ++i) {
    const char c = shape[i];
    if (c == ' ') continue;
    if (c == ',') ok = ++field == 0;
    else if (c >= '0' && c <= '9') digits[field + 1] += c;
    else ok = false;
  }
  ok = ok && field == 0 && !digits[0].empty() && digits[1] == "8";
  if (!ok) fail("rays must have shape (N, 8): ox oy oz tmin dx dy dz tmax; found shape " + shape);
  if (digits[0].size() > 15) fail("absurd ray count in shape " + shape);
  const size_t n = std::stoull(digits[0]);
  const size_t data = offset + header_len;
  if (bytes.size() - data != n * sizeof(Ray))
    fail("shape " + shape + " needs " + std::to_string(n * sizeof(Ray)) + " data bytes, file has " + std::to_string(bytes.size() - data));
  std::vector<Ray> rays(n);
  if (n) std::memcpy(rays.data(), bytes.data() + data, n * sizeof(Ray));
  return rays;
}

void write_hits_npy(const std::string& path, const std::vector<Hit>& hits) {
  write_file_atomic(path, write_npy("[('t', '<f4'), ('prim', '<i4'), ('u', '<f4'), ('v', '<f4')]",
                                    tuple_text(hits.size(), ",)"), hits.data(), hits.size() * sizeof(Hit)));
}

void write_rays_npy(const std::string& path, const std::vector<Ray>& rays) {
  write_file_atomic(path, write_npy("'<f4'", tuple_text(rays.size(), ", 8)"), rays.data(), rays.size() * sizeof(Ray)));
}

}  // namespace octrace::io
