#include "image.h"

#include <stb/stb_image_write.h>

#include <algorithm>

#include "file_bytes.h"
#include "octrace/error.h"

namespace octrace::io {

void Image::set(uint32_t x, uint32_t y, float r, float g, float b) {
  uint8_t* p = rgb.data() + (static_cast<size_t>(y) * width + x) * 3;
  for (float c : {r, g, b}) *p++ = static_cast<uint8_t>(std::clamp(c, 0.0f, 1.0f) * 255.0f + 0.5f);
}

void write_png(const std::string& path, const Image& image) {
  std::string png;
  auto sink = [](void* context, void* data, int size) { static_cast<std::string*>(context)->append(static_cast<char*>(data), size); };
  if (!stbi_write_png_to_func(sink, &png, static_cast<int>(image.width), static_cast<int>(image.height), 3, image.rgb.data(),
                              static_cast<int>(image.width * 3)))
    throw Error(path + ": PNG encoding failed");
  write_file_atomic(path, png);
}

}  // namespace octrace::io
