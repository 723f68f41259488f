// RGB images and PNG output (stb_image_write, Debian's libstb-dev).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace octrace::io {

struct Image {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> rgb;  ///< row-major, top row first
  Image(uint32_t w, uint32_t h) : width(w), height(h), rgb(static_cast<size_t>(w) * h * 3, 0) {}
  void set(uint32_t x, uint32_t y, float r, float g, float b);
};

/// Writes the image in the format its extension names: .png, .jpg or .jpeg (quality 95), .bmp,
/// .tga, or .hdr (Radiance, linear floats); any other extension is refused with the list.
void write_image(const std::string& path, const Image& image);
/// Throws octrace::Error naming `path` when write_image would refuse its extension, or when
/// it cannot be written there (io::check_writable): for commands to call before long work.
void check_image_path(const std::string& path);

}  // namespace octrace::io
