#include "image.h"

#include <stb/stb_image_write.h>

#include <algorithm>

#include "octrace/file_io.h"
#include "octrace/error.h"

namespace octrace::io {

void Image::set(uint32_t x, uint32_t y, float r, float g, float b) {
  uint8_t* p = rgb.data() + (static_cast<size_t>(y) * width + x) * 3;
  for (float c : {r, g, b}) *p++ = static_cast<uint8_t>(std::clamp(c, 0.0f, 1.0f) * 255.0f + 0.5f);
}

namespace {
constexpr const char* kFormats = ".png, .jpg, .jpeg, .bmp, .tga or .hdr";

bool known_format(const std::string& ext) {
  for (const char* e : {".png", ".jpg", ".jpeg", ".bmp", ".tga", ".hdr"})
    if (ext == e) return true;
  return false;
}
}  // namespace

void check_image_path(const std::string& path) {
  const std::string ext = extension_of(path);
  if (!known_format(ext))
    throw Error(path + ": cannot write images as '" + (ext.empty() ? "(no extension)" : ext) + "'; name the file " + kFormats);
  check_writable(path);
}

void write_image(const std::string& path, const Image& image) {
  check_image_path(path);
  const std::string ext = extension_of(path);
  std::string bytes;
  auto sink = [](void* context, void* data, int size) { static_cast<std::string*>(context)->append(static_cast<char*>(data), size); };
  const int w = static_cast<int>(image.width), h = static_cast<int>(image.height);
  int ok = 0;
  if (ext == ".png") ok = stbi_write_png_to_func(sink, &bytes, w, h, 3, image.rgb.data(), w * 3);
  else if (ext == ".jpg" || ext == ".jpeg") ok = stbi_write_jpg_to_func(sink, &bytes, w, h, 3, image.rgb.data(), 95);
  else if (ext == ".bmp") ok = stbi_write_bmp_to_func(sink, &bytes, w, h, 3, image.rgb.data());
  else if (ext == ".tga") ok = stbi_write_tga_to_func(sink, &bytes, w, h, 3, image.rgb.data());
  else {  // .hdr: the same values as floats in [0, 1]
    std::vector<float> value(image.rgb.size());
    for (size_t i = 0; i < value.size(); ++i) value[i] = image.rgb[i] / 255.0f;
    ok = stbi_write_hdr_to_func(sink, &bytes, w, h, 3, value.data());
  }
  if (!ok) throw Error(path + ": " + ext.substr(1) + " encoding failed");
  write_file_atomic(path, bytes);
}

}  // namespace octrace::io
