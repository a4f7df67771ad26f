#include "render/raster.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "mvp/core/error.hpp"

namespace mvp::tools {
namespace {

void check_rgb(const Image8& image, const char* what) {
  const std::size_t n = static_cast<std::size_t>(std::max(image.width, 0)) *
                        static_cast<std::size_t>(std::max(image.height, 0)) * 3;
  if (image.channels != 3 || image.width <= 0 || image.height <= 0 || image.pixels.size() != n)
    mvp::detail::fail(what, ": needs a 3-channel image with a matching buffer, got ", image.width,
                      "x", image.height, " with ", image.channels, " channels and ",
                      image.pixels.size(), " bytes");
}

std::uint8_t to_byte(float v) {
  return static_cast<std::uint8_t>(std::clamp(std::floor(v + 0.5f), 0.0f, 255.0f));
}

// Unchecked blend of an in-image pixel; coverage in (0, 1].
void blend_unchecked(Image8& image, int x, int y, Rgb c, float coverage) {
  std::uint8_t* p =
      image.pixels.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(image.width) +
                             static_cast<std::size_t>(x)) *
                                3;
  if (coverage >= 1.0f) {
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
    return;
  }
  p[0] = to_byte(float(p[0]) + coverage * (float(c.r) - float(p[0])));
  p[1] = to_byte(float(p[1]) + coverage * (float(c.g) - float(p[1])));
  p[2] = to_byte(float(p[2]) + coverage * (float(c.b) - float(p[2])));
}

// The pixels [a, b) whose cells meet the continuous interval [lo, hi], clipped to [0, n).
// Computed in double so that huge or infinite bounds cannot overflow an int.
bool pixel_span(double lo, double hi, int n, int& a, int& b) {
  if (!(lo <= hi)) return false;  // also false for NaN
  const double fa = std::max(std::floor(lo), 0.0), fb = std::min(std::ceil(hi), double(n));
  if (!(fa < fb)) return false;
  a = static_cast<int>(fa);
  b = static_cast<int>(fb);
  return true;
}

float coverage_of(float half_width, float dist, float alpha) {
  return std::clamp(half_width + 0.5f - dist, 0.0f, 1.0f) * alpha;
}

// Distance from the pixel centre (px, py) to the segment a-b (a == b: to the point).
float segment_distance(float px, float py, float ax, float ay, float bx, float by) {
  const float dx = bx - ax, dy = by - ay;
  const float len2 = dx * dx + dy * dy;
  float t = len2 > 0 ? ((px - ax) * dx + (py - ay) * dy) / len2 : 0.0f;
  t = std::clamp(t, 0.0f, 1.0f);
  return std::hypot(px - (ax + t * dx), py - (ay + t * dy));
}

bool finite(float a, float b) {
  return std::isfinite(a) && std::isfinite(b);
}

// 5 x 9 glyphs of printable ASCII (32..126), one byte per row, top row first, bit 4 the
// leftmost column. Rows 0..6 are above the baseline, rows 7..8 hold descenders.
constexpr std::uint8_t kGlyphs[95][kGlyphHeight] = {
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00},  // space
    {0x04, 0x04, 0x04, 0x04, 0x04, 0x00, 0x04, 0x00, 0x00},  // !
    {0x0a, 0x0a, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00},  // "
    {0x00, 0x0a, 0x1f, 0x0a, 0x1f, 0x0a, 0x00, 0x00, 0x00},  // #
    {0x04, 0x0f, 0x14, 0x0e, 0x05, 0x1e, 0x04, 0x00, 0x00},  // $
    {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03, 0x00, 0x00},  // %
    {0x0c, 0x12, 0x14, 0x08, 0x15, 0x12, 0x0d, 0x00, 0x00},  // &
    {0x04, 0x04, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00},  // quote
    {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02, 0x00, 0x00},  // (
    {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08, 0x00, 0x00},  // )
    {0x00, 0x04, 0x15, 0x0e, 0x15, 0x04, 0x00, 0x00, 0x00},  // *
    {0x00, 0x04, 0x04, 0x1f, 0x04, 0x04, 0x00, 0x00, 0x00},  // +
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c, 0x04, 0x08},  // ,
    {0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00, 0x00, 0x00},  // -
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c, 0x00, 0x00},  // .
    {0x01, 0x01, 0x02, 0x04, 0x08, 0x10, 0x10, 0x00, 0x00},  // /
    {0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e, 0x00, 0x00},  // 0
    {0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e, 0x00, 0x00},  // 1
    {0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f, 0x00, 0x00},  // 2
    {0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e, 0x00, 0x00},  // 3
    {0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02, 0x00, 0x00},  // 4
    {0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e, 0x00, 0x00},  // 5
    {0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e, 0x00, 0x00},  // 6
    {0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08, 0x00, 0x00},  // 7
    {0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e, 0x00, 0x00},  // 8
    {0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c, 0x00, 0x00},  // 9
    {0x00, 0x0c, 0x0c, 0x00, 0x0c, 0x0c, 0x00, 0x00, 0x00},  // :
    {0x00, 0x0c, 0x0c, 0x00, 0x0c, 0x0c, 0x08, 0x00, 0x00},  // ;
    {0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02, 0x00, 0x00},  // <
    {0x00, 0x00, 0x1f, 0x00, 0x1f, 0x00, 0x00, 0x00, 0x00},  // =
    {0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08, 0x00, 0x00},  // >
    {0x0e, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04, 0x00, 0x00},  // ?
    {0x0e, 0x11, 0x17, 0x15, 0x17, 0x10, 0x0f, 0x00, 0x00},  // @
    {0x0e, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11, 0x00, 0x00},  // A
    {0x1e, 0x11, 0x11, 0x1e, 0x11, 0x11, 0x1e, 0x00, 0x00},  // B
    {0x0e, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0e, 0x00, 0x00},  // C
    {0x1e, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1e, 0x00, 0x00},  // D
    {0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x1f, 0x00, 0x00},  // E
    {0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x10, 0x00, 0x00},  // F
    {0x0e, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0f, 0x00, 0x00},  // G
    {0x11, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11, 0x00, 0x00},  // H
    {0x0e, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e, 0x00, 0x00},  // I
    {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0c, 0x00, 0x00},  // J
    {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11, 0x00, 0x00},  // K
    {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1f, 0x00, 0x00},  // L
    {0x11, 0x1b, 0x15, 0x15, 0x11, 0x11, 0x11, 0x00, 0x00},  // M
    {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11, 0x00, 0x00},  // N
    {0x0e, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e, 0x00, 0x00},  // O
    {0x1e, 0x11, 0x11, 0x1e, 0x10, 0x10, 0x10, 0x00, 0x00},  // P
    {0x0e, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0d, 0x00, 0x00},  // Q
    {0x1e, 0x11, 0x11, 0x1e, 0x14, 0x12, 0x11, 0x00, 0x00},  // R
    {0x0f, 0x10, 0x10, 0x0e, 0x01, 0x01, 0x1e, 0x00, 0x00},  // S
    {0x1f, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x00, 0x00},  // T
    {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e, 0x00, 0x00},  // U
    {0x11, 0x11, 0x11, 0x11, 0x11, 0x0a, 0x04, 0x00, 0x00},  // V
    {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0a, 0x00, 0x00},  // W
    {0x11, 0x11, 0x0a, 0x04, 0x0a, 0x11, 0x11, 0x00, 0x00},  // X
    {0x11, 0x11, 0x0a, 0x04, 0x04, 0x04, 0x04, 0x00, 0x00},  // Y
    {0x1f, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1f, 0x00, 0x00},  // Z
    {0x0e, 0x08, 0x08, 0x08, 0x08, 0x08, 0x0e, 0x00, 0x00},  // [
    {0x10, 0x10, 0x08, 0x04, 0x02, 0x01, 0x01, 0x00, 0x00},  // backslash
    {0x0e, 0x02, 0x02, 0x02, 0x02, 0x02, 0x0e, 0x00, 0x00},  // ]
    {0x04, 0x0a, 0x11, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00},  // ^
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1f, 0x00},  // _
    {0x08, 0x04, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00},  // `
    {0x00, 0x00, 0x0e, 0x01, 0x0f, 0x11, 0x0f, 0x00, 0x00},  // a
    {0x10, 0x10, 0x1e, 0x11, 0x11, 0x11, 0x1e, 0x00, 0x00},  // b
    {0x00, 0x00, 0x0e, 0x10, 0x10, 0x11, 0x0e, 0x00, 0x00},  // c
    {0x01, 0x01, 0x0f, 0x11, 0x11, 0x11, 0x0f, 0x00, 0x00},  // d
    {0x00, 0x00, 0x0e, 0x11, 0x1f, 0x10, 0x0e, 0x00, 0x00},  // e
    {0x06, 0x09, 0x08, 0x1c, 0x08, 0x08, 0x08, 0x00, 0x00},  // f
    {0x00, 0x00, 0x0f, 0x11, 0x11, 0x11, 0x0f, 0x01, 0x0e},  // g
    {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11, 0x00, 0x00},  // h
    {0x04, 0x00, 0x0c, 0x04, 0x04, 0x04, 0x0e, 0x00, 0x00},  // i
    {0x02, 0x00, 0x06, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0c},  // j
    {0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12, 0x00, 0x00},  // k
    {0x0c, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e, 0x00, 0x00},  // l
    {0x00, 0x00, 0x1a, 0x15, 0x15, 0x15, 0x15, 0x00, 0x00},  // m
    {0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11, 0x00, 0x00},  // n
    {0x00, 0x00, 0x0e, 0x11, 0x11, 0x11, 0x0e, 0x00, 0x00},  // o
    {0x00, 0x00, 0x1e, 0x11, 0x11, 0x11, 0x1e, 0x10, 0x10},  // p
    {0x00, 0x00, 0x0f, 0x11, 0x11, 0x11, 0x0f, 0x01, 0x01},  // q
    {0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10, 0x00, 0x00},  // r
    {0x00, 0x00, 0x0f, 0x10, 0x0e, 0x01, 0x1e, 0x00, 0x00},  // s
    {0x08, 0x08, 0x1c, 0x08, 0x08, 0x09, 0x06, 0x00, 0x00},  // t
    {0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0d, 0x00, 0x00},  // u
    {0x00, 0x00, 0x11, 0x11, 0x11, 0x0a, 0x04, 0x00, 0x00},  // v
    {0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0a, 0x00, 0x00},  // w
    {0x00, 0x00, 0x11, 0x0a, 0x04, 0x0a, 0x11, 0x00, 0x00},  // x
    {0x00, 0x00, 0x11, 0x11, 0x11, 0x11, 0x0f, 0x01, 0x0e},  // y
    {0x00, 0x00, 0x1f, 0x02, 0x04, 0x08, 0x1f, 0x00, 0x00},  // z
    {0x02, 0x04, 0x04, 0x08, 0x04, 0x04, 0x02, 0x00, 0x00},  // {
    {0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x00, 0x00},  // |
    {0x08, 0x04, 0x04, 0x02, 0x04, 0x04, 0x08, 0x00, 0x00},  // }
    {0x00, 0x00, 0x08, 0x15, 0x02, 0x00, 0x00, 0x00, 0x00},  // ~
};

const std::uint8_t* glyph(char c) {
  const int code = static_cast<unsigned char>(c);
  return kGlyphs[(code >= 32 && code <= 126 ? code : '?') - 32];
}

}  // namespace

Image8 make_canvas(int width, int height, Rgb fill) {
  if (width <= 0 || height <= 0)
    mvp::detail::fail("make_canvas: size ", width, "x", height, " (must be positive)");
  Image8 img{width, height, 3, {}};
  img.pixels.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
  for (std::size_t i = 0; i < img.pixels.size(); i += 3) {
    img.pixels[i] = fill.r;
    img.pixels[i + 1] = fill.g;
    img.pixels[i + 2] = fill.b;
  }
  return img;
}

Image8 to_rgb(const Image8& image, float brightness) {
  if (!(brightness >= 0.0f && brightness <= 1.0f))
    mvp::detail::fail("to_rgb: brightness = ", brightness, " (need [0, 1])");
  const int ch = image.channels;
  const std::size_t n = static_cast<std::size_t>(std::max(image.width, 0)) *
                        static_cast<std::size_t>(std::max(image.height, 0));
  if (ch < 1 || ch > 4 || image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != n * static_cast<std::size_t>(ch))
    mvp::detail::fail("to_rgb: ", image.width, "x", image.height, " image with ", ch,
                      " channels and ", image.pixels.size(), " bytes");
  Image8 out{image.width, image.height, 3, std::vector<std::uint8_t>(n * 3)};
  std::array<std::uint8_t, 256> scaled;
  for (std::size_t v = 0; v < 256; ++v) scaled[v] = to_byte(brightness * float(v));
  // Channels 0..2 of RGB(A), or the grey channel (grey+alpha: channel 0) three times.
  const std::size_t src_ch = static_cast<std::size_t>(ch);
  const std::uint8_t* s = image.pixels.data();
  std::uint8_t* d = out.pixels.data();
  if (ch <= 2) {
    for (std::size_t i = 0; i < n; ++i, s += src_ch, d += 3) d[0] = d[1] = d[2] = scaled[s[0]];
  } else {
    for (std::size_t i = 0; i < n; ++i, s += src_ch, d += 3) {
      d[0] = scaled[s[0]];
      d[1] = scaled[s[1]];
      d[2] = scaled[s[2]];
    }
  }
  return out;
}

Rgb pixel_at(const Image8& image, int x, int y) {
  check_rgb(image, "pixel_at");
  if (x < 0 || y < 0 || x >= image.width || y >= image.height)
    mvp::detail::fail("pixel_at: (", x, ", ", y, ") outside the ", image.width, "x", image.height,
                      " image");
  const std::uint8_t* p =
      image.pixels.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(image.width) +
                             static_cast<std::size_t>(x)) *
                                3;
  return {p[0], p[1], p[2]};
}

void blend_pixel(Image8& image, int x, int y, Rgb colour, float alpha) {
  check_rgb(image, "blend_pixel");
  if (x < 0 || y < 0 || x >= image.width || y >= image.height || !(alpha > 0)) return;
  blend_unchecked(image, x, y, colour, std::min(alpha, 1.0f));
}

Rgb mix(Rgb a, Rgb b, float t) {
  t = std::isnan(t) ? 0.0f : std::clamp(t, 0.0f, 1.0f);
  return {to_byte(float(a.r) + t * (float(b.r) - float(a.r))),
          to_byte(float(a.g) + t * (float(b.g) - float(a.g))),
          to_byte(float(a.b) + t * (float(b.b) - float(a.b)))};
}

void fill_rect(Image8& image, int x0, int y0, int x1, int y1, Rgb colour, float alpha) {
  check_rgb(image, "fill_rect");
  if (!(alpha > 0)) return;
  alpha = std::min(alpha, 1.0f);
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, image.width);
  y1 = std::min(y1, image.height);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) blend_unchecked(image, x, y, colour, alpha);
}

void fill_disc(Image8& image, float cx, float cy, float radius, Rgb colour, float alpha) {
  check_rgb(image, "fill_disc");
  if (!finite(cx, cy) || !(radius > 0) || !std::isfinite(radius) || !(alpha > 0)) return;
  alpha = std::min(alpha, 1.0f);
  const double reach = double(radius) + 0.5;
  int x0, x1, y0, y1;
  if (!pixel_span(cx - reach, cx + reach, image.width, x0, x1) ||
      !pixel_span(cy - reach, cy + reach, image.height, y0, y1))
    return;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const float d = std::hypot(float(x) + 0.5f - cx, float(y) + 0.5f - cy);
      const float a = coverage_of(radius, d, alpha);
      if (a > 0) blend_unchecked(image, x, y, colour, a);
    }
}

void draw_ring(Image8& image, float cx, float cy, float radius, float width, Rgb colour,
               float alpha) {
  check_rgb(image, "draw_ring");
  if (!finite(cx, cy) || !(radius >= 0) || !std::isfinite(radius) || !(width > 0) ||
      !std::isfinite(width) || !(alpha > 0))
    return;
  alpha = std::min(alpha, 1.0f);
  const float half = 0.5f * width;
  const double reach = double(radius) + double(half) + 0.5;
  int x0, x1, y0, y1;
  if (!pixel_span(cx - reach, cx + reach, image.width, x0, x1) ||
      !pixel_span(cy - reach, cy + reach, image.height, y0, y1))
    return;
  const double outer = reach, inner = double(radius) - double(half) - 0.5;
  for (int y = y0; y < y1; ++y) {
    // Per row only the pixels whose centres can be within reach of the circle: the outer
    // disc's chord minus the inner disc's chord (up to two spans).
    const double dy = double(y) + 0.5 - double(cy);
    const double o2 = outer * outer - dy * dy;
    if (o2 < 0) continue;
    const double xo = std::sqrt(o2) + 1.0;
    const double i2 = inner > 0 ? inner * inner - dy * dy : -1.0;
    const double xi = i2 > 0 ? std::sqrt(i2) - 1.0 : -1.0;
    const auto span = [&](double lo, double hi) {
      int a, b;
      if (!pixel_span(lo, hi, image.width, a, b)) return;
      for (int x = std::max(a, x0); x < std::min(b, x1); ++x) {
        const float d = std::hypot(float(x) + 0.5f - cx, float(y) + 0.5f - cy);
        const float cov = coverage_of(half, std::abs(d - radius), alpha);
        if (cov > 0) blend_unchecked(image, x, y, colour, cov);
      }
    };
    if (xi > 0) {
      span(double(cx) - xo, double(cx) - xi);
      span(double(cx) + xi, double(cx) + xo);
    } else {
      span(double(cx) - xo, double(cx) + xo);
    }
  }
}

bool clip_segment(float& x0, float& y0, float& x1, float& y1, float xmin, float ymin, float xmax,
                  float ymax) {
  if (!finite(x0, y0) || !finite(x1, y1)) return false;
  const float dx = x1 - x0, dy = y1 - y0;
  const float p[4] = {-dx, dx, -dy, dy};
  const float q[4] = {x0 - xmin, xmax - x0, y0 - ymin, ymax - y0};
  float t0 = 0.0f, t1 = 1.0f;
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0.0f) {
      if (q[k] < 0.0f) return false;  // parallel to this border and outside it
      continue;
    }
    const float r = q[k] / p[k];
    if (p[k] < 0.0f)
      t0 = std::max(t0, r);
    else
      t1 = std::min(t1, r);
    if (t0 > t1) return false;
  }
  const float ax = x0, ay = y0;
  x0 = ax + t0 * dx;
  y0 = ay + t0 * dy;
  x1 = ax + t1 * dx;
  y1 = ay + t1 * dy;
  return true;
}

void draw_line(Image8& image, float x0, float y0, float x1, float y1, float width, Rgb colour,
               float alpha) {
  check_rgb(image, "draw_line");
  if (!(width > 0) || !std::isfinite(width) || !(alpha > 0)) return;
  alpha = std::min(alpha, 1.0f);
  const float half = 0.5f * width;
  // Clip to the image grown by the pen, so that long or far-away segments cost only the
  // visible part and every coordinate below is small.
  const float m = half + 2.0f;
  if (!clip_segment(x0, y0, x1, y1, -m, -m, float(image.width) + m, float(image.height) + m))
    return;
  const bool steep = std::abs(y1 - y0) > std::abs(x1 - x0);
  // Walk the major axis; per major pixel, the minor pixels within reach of the segment (the
  // segment moves at most one minor pixel per major pixel, the pen reaches sqrt(2) * half).
  const float a0 = steep ? y0 : x0, a1 = steep ? y1 : x1;
  const float b0 = steep ? x0 : y0, b1 = steep ? x1 : y1;
  const int n_major = steep ? image.height : image.width;
  const int n_minor = steep ? image.width : image.height;
  const float reach = half + 1.0f;
  int i0, i1;
  if (!pixel_span(std::min(a0, a1) - reach, std::max(a0, a1) + reach, n_major, i0, i1)) return;
  const float da = a1 - a0;
  for (int i = i0; i < i1; ++i) {
    const float ac = float(i) + 0.5f;
    auto minor_at = [&](float a) {
      const float t = da != 0.0f ? std::clamp((a - a0) / da, 0.0f, 1.0f) : 0.0f;
      return b0 + t * (b1 - b0);
    };
    const float bl = minor_at(ac - 0.5f), bh = minor_at(ac + 0.5f);
    int j0, j1;
    if (!pixel_span(std::min(bl, bh) - 1.5f * half - 1.0f, std::max(bl, bh) + 1.5f * half + 1.0f,
                    n_minor, j0, j1))
      continue;
    for (int j = j0; j < j1; ++j) {
      const float bc = float(j) + 0.5f;
      const float d = steep ? segment_distance(bc, ac, x0, y0, x1, y1)
                            : segment_distance(ac, bc, x0, y0, x1, y1);
      const float a = coverage_of(half, d, alpha);
      if (a > 0) blend_unchecked(image, steep ? j : i, steep ? i : j, colour, a);
    }
  }
}

const std::array<Rgb, 9>& colour_map_anchors() {
  // Near (t = 0) to far (t = 1): a turbo-like hue ramp that stays bright at both ends, so
  // that near and far points both read on a dimmed photograph.
  static constexpr std::array<Rgb, 9> anchors = {{{200, 16, 8},
                                                  {245, 72, 16},
                                                  {252, 150, 30},
                                                  {240, 220, 40},
                                                  {160, 245, 60},
                                                  {60, 230, 130},
                                                  {30, 200, 220},
                                                  {50, 130, 250},
                                                  {110, 70, 230}}};
  return anchors;
}

Rgb colour_map(float t) {
  t = std::isnan(t) ? 1.0f : std::clamp(t, 0.0f, 1.0f);
  const auto& a = colour_map_anchors();
  const float k = t * 8.0f;
  const int i = std::min(static_cast<int>(k), 7);
  return mix(a[static_cast<std::size_t>(i)], a[static_cast<std::size_t>(i) + 1], k - float(i));
}

Rgb class_colour(int class_id) {
  static constexpr std::array<Rgb, 10> palette = {{
      {0, 130, 255},    // car
      {255, 130, 0},    // truck
      {255, 205, 160},  // trailer
      {230, 25, 75},    // bus
      {255, 225, 25},   // construction_vehicle
      {70, 240, 240},   // bicycle
      {200, 100, 255},  // motorcycle
      {60, 220, 75},    // pedestrian
      {255, 100, 200},  // traffic_cone
      {185, 125, 60},   // barrier
  }};
  if (class_id < 0) return kNoClassColour;
  return palette[static_cast<std::size_t>(class_id) % palette.size()];
}

Rgb text_colour_on(Rgb background) {
  const float luma = 0.299f * background.r + 0.587f * background.g + 0.114f * background.b;
  return luma > 140.0f ? Rgb{0, 0, 0} : Rgb{255, 255, 255};
}

int text_width(std::string_view text, int scale) {
  if (text.empty() || scale <= 0) return 0;
  return (static_cast<int>(text.size()) * kGlyphAdvance - 1) * scale;
}

int draw_text(Image8& image, int x, int y, std::string_view text, Rgb colour, int scale) {
  check_rgb(image, "draw_text");
  if (scale <= 0) return 0;
  int gx = x;
  for (const char c : text) {
    const std::uint8_t* rows = glyph(c);
    for (int r = 0; r < kGlyphHeight; ++r)
      for (int col = 0; col < kGlyphWidth; ++col)
        if (rows[r] & (0x10 >> col))
          fill_rect(image, gx + col * scale, y + r * scale, gx + (col + 1) * scale,
                    y + (r + 1) * scale, colour);
    gx += kGlyphAdvance * scale;
  }
  return text_width(text, scale);
}

}  // namespace mvp::tools
