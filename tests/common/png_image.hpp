#pragma once
// A PNG read back for a test that checks a picture by its pixels (the view's
// screenshots): stb_image from Debian (libstb-dev). Its implementation is
// compiled here, so include this header from one file of a test program only.

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wcast-align"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wnull-dereference"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>
#pragma GCC diagnostic pop

#include <cstdlib>
#include <filesystem>
#include <vector>

namespace backdrive::test {

struct Image {
  int w = 0, h = 0;
  std::vector<unsigned char> rgb;
  /// Pixels within `tol` of the colour, in the left `x_fraction` of the picture (the patient's screen).
  int count(int r, int g, int b, double x_fraction = 0.58, int tol = 6) const {
    int n = 0;
    const int x_end = static_cast<int>(x_fraction * w);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < x_end; ++x) {
        const unsigned char* p = &rgb[3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x))];
        if (std::abs(p[0] - r) <= tol && std::abs(p[1] - g) <= tol && std::abs(p[2] - b) <= tol) ++n;
      }
    }
    return n;
  }
};

inline Image load_png(const std::filesystem::path& p) {
  Image im;
  int n = 0;
  unsigned char* data = stbi_load(p.string().c_str(), &im.w, &im.h, &n, 3);
  if (data == nullptr) return im;
  im.rgb.assign(data, data + static_cast<std::size_t>(im.w) * static_cast<std::size_t>(im.h) * 3U);
  stbi_image_free(data);
  return im;
}

}  // namespace backdrive::test
