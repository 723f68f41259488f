// Files as octrace reads and writes them: whole-file reading that unpacks gzip, atomic writes,
// and the checks its commands make before long work; every error names the file.
#pragma once
#include <cstdint>
#include <functional>
#include <ostream>
#include <string>

namespace octrace::io {

/// Reads the file into memory; a gzip stream (magic 1f 8b) is decompressed.
std::string read_file_bytes(const std::string& path);

/// Throws octrace::Error naming `path` when a file of `size` bytes is over the memory budget
/// (octrace::default_memory_budget()): checked before anything is read.
void check_budget(const std::string& path, uint64_t size);

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so an
/// interrupted write never leaves a half file.
void write_file_atomic(const std::string& path, const std::string& bytes);
/// The same with the bytes written by `write` to the temporary file as they are made, for
/// outputs too large to hold twice (an .oct of 10M triangles is 1.15 GB).
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write);

/// Throws octrace::Error naming `path` when it cannot be written: its folder is missing or not
/// writable, or it is a folder. Commands call it before long work, not after.
void check_writable(const std::string& path);

/// The file name's extension, lower case, with its dot (".png"); "" when it has none.
std::string extension_of(const std::string& path);

}  // namespace octrace::io
