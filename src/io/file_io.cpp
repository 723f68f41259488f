#include "octrace/file_io.h"

#include <zlib.h>

#include <cerrno>
#include <cstdio>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "octrace/error.h"
#include "octrace/octree.h"

namespace octrace::io {

namespace {
std::string read_gzip(const std::string& path, uint64_t limit) {
  gzFile gz = gzopen(path.c_str(), "rb");
  if (!gz) throw Error(path + ": cannot open: " + std::strerror(errno));
  std::string out;
  char buf[1 << 16];
  for (;;) {
    const int n = gzread(gz, buf, sizeof buf);
    if (n < 0) {
      int code = 0;
      const std::string msg = gzerror(gz, &code);
      gzclose(gz);
      throw Error(path + ": corrupt gzip data after " + std::to_string(out.size()) + " bytes: " + msg);
    }
    if (n == 0) break;
    out.append(buf, static_cast<size_t>(n));
    if (out.size() > limit) {
      gzclose(gz);
      throw Error(path + ": decompresses to more than " + std::to_string(limit >> 20) + " MiB, over the memory budget");
    }
  }
  gzclose(gz);
  return out;
}
}  // namespace

void check_budget(const std::string& path, uint64_t size) {
  const uint64_t limit = default_memory_budget();
  if (size > limit) throw Error(path + ": " + std::to_string(size >> 20) + " MiB, more than the memory budget of " + std::to_string(limit >> 20) + " MiB");
}

std::string read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open: " + std::strerror(errno));
  unsigned char magic[2] = {0, 0};
  in.read(reinterpret_cast<char*>(magic), 2);
  if (in.gcount() == 2 && magic[0] == 0x1f && magic[1] == 0x8b) return read_gzip(path, default_memory_budget());
  in.clear();
  in.seekg(0, std::ios::end);
  const auto size = static_cast<size_t>(in.tellg());
  check_budget(path, size);
  in.seekg(0);
  std::string bytes(size, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (static_cast<size_t>(in.gcount()) != size) throw Error(path + ": read failed");
  return bytes;
}

void check_writable(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw Error(path + ": is a folder, not a file name");
  const fs::path folder = fs::path(path).parent_path().empty() ? fs::path(".") : fs::path(path).parent_path();
  if (!fs::is_directory(folder, ec)) throw Error(path + ": cannot write: folder " + folder.string() + " does not exist");
  if (access(folder.c_str(), W_OK) != 0) throw Error(path + ": cannot write: folder " + folder.string() + " is not writable");
}

std::string extension_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

void write_file_atomic(const std::string& path, const std::string& bytes) {
  write_file_atomic(path, [&](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
}

void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write) {
  const std::string tmp = path + ".tmp." + std::to_string(getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(path + ": cannot write: " + std::strerror(errno));
    write(out);
    out.flush();
    if (!out) {
      out.close();
      std::remove(tmp.c_str());
      throw Error(path + ": write failed (disk full?)");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw Error(path + ": cannot rename temporary file: " + why);
  }
}

}  // namespace octrace::io
