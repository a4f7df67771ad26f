#include "render/draw.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <future>
#include <numeric>
#include <optional>
#include <string>
#include <thread>

#include "mvp/camera/pixel_convention.hpp"
#include "mvp/camera/projection.hpp"
#include "mvp/core/error.hpp"
#include "render/raster.hpp"

namespace mvp::tools {
namespace {

constexpr Rgb kCanvas{22, 24, 30};     // camera pictures without an image
constexpr Rgb kBevCanvas{16, 18, 24};  // bird's-eye view background
constexpr Rgb kPanel{0, 0, 0};         // legend panels and halos (blended)
constexpr Rgb kText{235, 235, 235};
constexpr Rgb kGrid{52, 58, 70};
constexpr Rgb kGridText{120, 128, 145};
constexpr Rgb kRealPoint{205, 210, 220};
constexpr Rgb kWhite{255, 255, 255};

// Sizes of marks and text for one picture, from a reference look at 1600x900 (nuScenes): a
// 2 px point radius there, scaled by the square root of the area ratio so that marks keep
// their share of the picture, with floors that keep them visible on small pictures.
struct Style {
  float f = 1;  // scale against 1600x900
  float point_radius = 2;
  float ring_radius = 3.5f, ring_width = 1.5f;
  int outline = 2;
  int text = 2;  // font scale
  int pad = 4;   // panel padding, pixels
};

Style style_for(ImageSize size) {
  Style s;
  s.f = std::clamp(std::sqrt(float(size.width) * float(size.height) / (1600.0f * 900.0f)), 0.3f,
                   4.0f);
  s.point_radius = std::max(1.2f, 2.0f * s.f);
  s.ring_radius = std::max(3.0f, 3.5f * s.f);
  s.ring_width = std::max(1.4f, 1.5f * s.f);
  s.outline = std::max(2, static_cast<int>(std::lround(2.0f * s.f)));
  // Text shrinks slower than the marks: scale 2 from 1242x375 (KITTI) to 1600x900.
  s.text = std::max(1, static_cast<int>(std::lround(2.0f * std::sqrt(s.f))));
  s.pad = 2 * s.text;
  return s;
}

void check_options(const PictureOptions& o) {
  if (!(std::isfinite(o.max_depth_m) && o.max_depth_m > 0))
    detail::fail("pictures: max_depth_m = ", o.max_depth_m, " (must be finite and > 0)");
  if (!(o.brightness >= 0 && o.brightness <= 1))
    detail::fail("pictures: brightness = ", o.brightness, " (need [0, 1])");
  if (!(std::isfinite(o.bev_range_m) && o.bev_range_m > 0))
    detail::fail("pictures: bev_range_m = ", o.bev_range_m, " (must be finite and > 0)");
  if (o.bev_size_px < 64 || o.bev_size_px > 8192)
    detail::fail("pictures: bev_size_px = ", o.bev_size_px, " (need 64..8192)");
  if (o.threads < 0) detail::fail("pictures: threads = ", o.threads, " (need >= 0)");
  if (o.max_picture_pixels < (1 << 12))
    detail::fail("pictures: max_picture_pixels = ", o.max_picture_pixels, " (need >= 4096)");
}

void check_inputs(const PictureInputs& in) {
  if (in.cameras.size() != in.calib.cameras.size())
    detail::fail("pictures: ", in.cameras.size(), " cameras for ", in.calib.cameras.size(),
                 " cameras in the calibration");
  for (std::size_t c = 0; c < in.cameras.size(); ++c)
    if (in.cameras[c].size != in.calib.cameras[c].size)
      detail::fail("pictures: camera ", in.calib.cameras[c].name, " is ", in.cameras[c].size.width,
                   "x", in.cameras[c].size.height, ", the calibration says ",
                   in.calib.cameras[c].size.width, "x", in.calib.cameras[c].size.height);
  validate_detections(
      in.detections, in.cameras.size(), [&](std::size_t c) { return in.cameras[c].size; },
      in.classes.size());
}

// Lowest class id with the largest one-hot value (features: K one-hot values, then the score);
// -1 when no value is positive.
int class_of_feature(std::span<const float> feature, int num_classes) {
  int best = -1;
  float best_value = 0;
  const int k = std::min<int>(num_classes, static_cast<int>(feature.size()));
  for (int i = 0; i < k; ++i)
    if (feature[static_cast<std::size_t>(i)] > best_value) {
      best_value = feature[static_cast<std::size_t>(i)];
      best = i;
    }
  return best;
}

int virtual_class(const PictureInputs& in, std::size_t i) {
  const VirtualPoint<float>& vp = in.out.virtual_points[i];
  if (vp.detection >= 0 && static_cast<std::size_t>(vp.detection) < in.detections.size())
    return in.detections[static_cast<std::size_t>(vp.detection)].class_id;
  if (in.out.virtual_features.size() >= (i + 1) * in.out.feature_size())
    return class_of_feature(in.out.virtual_feature(i), in.out.num_classes);
  return -1;
}

// A translucent dark panel behind legends and labels.
void panel(Image8& img, int x0, int y0, int x1, int y1) {
  fill_rect(img, x0, y0, x1, y1, kPanel, 0.62f);
}

// Tick spacing of about max / 5 from the 1-2-5 series.
float tick_step(float max_value) {
  const float raw = max_value / 5.0f;
  const float decade = std::pow(10.0f, std::floor(std::log10(raw)));
  for (const float m : {1.0f, 2.0f, 5.0f})
    if (m * decade >= raw * 0.999f) return m * decade;
  return 10.0f * decade;
}

std::string format_number(float v) {
  char buf[32];
  if (std::abs(v - std::round(v)) < 1e-3f)
    std::snprintf(buf, sizeof buf, "%d", static_cast<int>(std::lround(v)));
  else
    std::snprintf(buf, sizeof buf, "%.1f", double(v));
  return buf;
}

struct Rect {
  int x0, y0, x1, y1;  // [x0, x1) x [y0, y1)
  bool overlaps(const Rect& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
};

// ---------------------------------------------------------------- camera pictures

}  // namespace

// Camera pictures larger than options.max_picture_pixels are drawn at a reduced size, the
// largest with the camera's aspect ratio (sides rounded down) within the cap. Each picture
// pixel t then shows the camera pixel under its centre, src(t) = floor((t + 0.5) * full /
// scaled) (nearest neighbour), for the background and the masks alike.
ImageSize picture_size(ImageSize cam, const PictureOptions& o) {
  const double pixels = double(cam.width) * double(cam.height);
  if (pixels <= double(o.max_picture_pixels)) return cam;
  const double f = std::sqrt(double(o.max_picture_pixels) / pixels);
  ImageSize s{std::max(1, static_cast<int>(std::floor(double(cam.width) * f))),
              std::max(1, static_cast<int>(std::floor(double(cam.height) * f)))};
  // A side that rounded up to 1 pixel (a camera far wider than high, or the reverse): the
  // other side takes the whole cap.
  if (std::int64_t{s.width} * s.height > o.max_picture_pixels) {
    if (s.height == 1) s.width = static_cast<int>(o.max_picture_pixels);
    if (s.width == 1) s.height = static_cast<int>(o.max_picture_pixels);
  }
  return s;
}

namespace {

int source_index(int t, int full, int scaled) {
  return static_cast<int>((2 * std::int64_t{t} + 1) * full / (2 * std::int64_t{scaled}));
}

// The first picture index t whose source_index is >= x: (2t + 1) * full >= 2 * scaled * x.
int first_target(int x, int full, int scaled) {
  const std::int64_t num = 2 * std::int64_t{scaled} * x - full, den = 2 * std::int64_t{full};
  const std::int64_t t = num <= 0 ? 0 : (num + den - 1) / den;
  return static_cast<int>(std::min<std::int64_t>(t, scaled));
}

}  // namespace

InstanceMask downscale_mask(const InstanceMask& mask, ImageSize to) {
  const ImageSize from = mask.image_size();
  MaskBuilder builder(to);
  const PixelBox b = mask.box();
  for (int ty = first_target(b.y0, from.height, to.height);
       ty < to.height && source_index(ty, from.height, to.height) < b.y1; ++ty)
    for (const PixelRun& run : mask.row_runs(source_index(ty, from.height, to.height)))
      builder.add_run(ty, first_target(run.x_begin, from.width, to.width),
                      first_target(run.x_end, from.width, to.width));
  return std::move(builder).build();
}

namespace {

Image8 scale_image(const Image8& rgb, ImageSize to) {
  Image8 out{to.width, to.height, 3,
             std::vector<std::uint8_t>(std::size_t(to.width) * std::size_t(to.height) * 3)};
  std::vector<std::size_t> column(static_cast<std::size_t>(to.width));
  for (int tx = 0; tx < to.width; ++tx)
    column[std::size_t(tx)] = std::size_t(source_index(tx, rgb.width, to.width)) * 3;
  std::uint8_t* d = out.pixels.data();
  for (int ty = 0; ty < to.height; ++ty) {
    const std::uint8_t* row =
        rgb.pixels.data() +
        std::size_t(source_index(ty, rgb.height, to.height)) * std::size_t(rgb.width) * 3;
    for (int tx = 0; tx < to.width; ++tx, d += 3) std::copy_n(row + column[std::size_t(tx)], 3, d);
  }
  return out;
}

// The camera image (checked against calib.json from its header, before decoding) or a canvas,
// at the picture size.
Image8 camera_background(const PictureInputs& in, std::size_t c, ImageSize picture,
                         const PictureOptions& o) {
  const io::CameraCalib& cc = in.calib.cameras[c];
  if (!in.frame_dir.empty() && !cc.file.empty()) {
    const std::filesystem::path file = in.frame_dir / cc.file;
    std::error_code ec;
    // Pictures are best effort: a missing image gives the canvas, a broken one throws.
    if (std::filesystem::exists(file, ec)) {
      const EncodedImage encoded = read_encoded_image(file);
      if (encoded.info.size() != cc.size)
        detail::fail(file.string(), ": image is ", encoded.info.width, "x", encoded.info.height,
                     ", calib.json says ", cc.size.width, "x", cc.size.height, " for camera ",
                     cc.name);
      Image8 rgb = to_rgb(decode_image(encoded, 3), o.brightness);
      return picture == cc.size ? rgb : scale_image(rgb, picture);
    }
  }
  return make_canvas(picture.width, picture.height, kCanvas);
}

void tint_mask(Image8& img, const InstanceMask& mask, Rgb colour, float alpha) {
  const PixelBox b = mask.box();
  for (int y = b.y0; y < b.y1; ++y)
    for (const PixelRun& run : mask.row_runs(y))
      fill_rect(img, run.x_begin, y, run.x_end, y + 1, colour, alpha);
}

// Calls f(x, y) for every mask pixel within Chebyshev distance `t` of a non-mask pixel
// (pixels outside the image count as non-mask): the mask minus its erosion by a
// (2t+1) x (2t+1) square, computed on the mask's box grown by t.
template <class F>
void for_each_outline_pixel(const InstanceMask& mask, int t, F&& f) {
  const PixelBox b = mask.box();
  if (b.empty()) return;
  const int w = b.width() + 2 * t, h = b.height() + 2 * t;
  const int ox = b.x0 - t, oy = b.y0 - t;
  const auto at = [w](int x, int y) {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
  };
  std::vector<std::uint8_t> m(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0);
  for (int y = b.y0; y < b.y1; ++y)
    for (const PixelRun& run : mask.row_runs(y))
      std::fill(m.begin() + static_cast<std::ptrdiff_t>(at(run.x_begin - ox, y - oy)),
                m.begin() + static_cast<std::ptrdiff_t>(at(run.x_end - ox, y - oy)), 1);
  // Separable erosion: minimum over the row window, then over the column window (the grown
  // border is 0, so windows never leave the buffer).
  std::vector<std::uint8_t> row_min(m.size(), 0), eroded(m.size(), 0);
  for (int y = 0; y < h; ++y)
    for (int x = t; x < w - t; ++x) {
      std::uint8_t v = 1;
      for (int dx = -t; dx <= t && v; ++dx) v = m[at(x + dx, y)];
      row_min[at(x, y)] = v;
    }
  for (int y = t; y < h - t; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t v = 1;
      for (int dy = -t; dy <= t && v; ++dy) v = row_min[at(x, y + dy)];
      eroded[at(x, y)] = v;
    }
  const ImageSize size = mask.image_size();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!m[at(x, y)]) continue;
      const int ix = x + ox, iy = y + oy;
      const bool near_border = ix < t || iy < t || ix >= size.width - t || iy >= size.height - t;
      if (!eroded[at(x, y)] || near_border) f(ix, iy);
    }
}

// Labels go above the mask's box at its left edge, else inside its top-left corner, else below
// it, whichever first overlaps nothing placed before (callers place the best detections
// first); a label with no free place is left out, so that crowded scenes stay readable.
void draw_label(Image8& img, std::vector<Rect>& placed, const PixelBox& box,
                const std::string& text, Rgb colour, const Style& s) {
  const int lw = text_width(text, s.text) + 2 * s.text, lh = text_height(s.text) + 2 * s.text;
  const int x = std::clamp(box.x0, 0, std::max(0, img.width - lw));
  for (const int y_want : {box.y0 - lh, box.y0, box.y1}) {
    const int y = std::clamp(y_want, 0, std::max(0, img.height - lh));
    const Rect r{x, y, x + lw, y + lh};
    if (std::any_of(placed.begin(), placed.end(), [&](const Rect& p) { return p.overlaps(r); }))
      continue;
    placed.push_back(r);
    fill_rect(img, r.x0, r.y0, r.x1, r.y1, colour, 0.9f);
    draw_text(img, x + s.text, y + s.text, text, text_colour_on(colour), s.text);
    return;
  }
}

Rect draw_depth_legend(Image8& img, const PictureOptions& o, const Style& s) {
  const int bar_w = static_cast<int>(std::lround(std::min(0.3f * float(img.width), 420.0f * s.f)));
  const int bar_h = std::max(6, static_cast<int>(std::lround(12.0f * s.f)));
  const int th = text_height(s.text);
  const std::string title = "lidar depth (m)";
  const std::string far_label = format_number(o.max_depth_m) + "+";
  const int w =
      std::max(bar_w + text_width(far_label, s.text), text_width(title, s.text)) + 2 * s.pad;
  const int h = th + bar_h + th + 4 * s.pad;
  const int x0 = img.width - w - s.pad, y0 = img.height - h - s.pad;
  panel(img, x0, y0, x0 + w, y0 + h);
  draw_text(img, x0 + s.pad, y0 + s.pad, title, kText, s.text);
  const int bx = x0 + s.pad, by = y0 + 2 * s.pad + th;
  for (int i = 0; i < bar_w; ++i)
    fill_rect(img, bx + i, by, bx + i + 1, by + bar_h,
              colour_map((float(i) + 0.5f) / float(std::max(bar_w, 1))));
  const float step = tick_step(o.max_depth_m);
  for (int k = 0;; ++k) {
    const float d = float(k) * step;
    if (d > o.max_depth_m * 1.0001f) break;
    const int x = bx + static_cast<int>(std::lround(d / o.max_depth_m * float(bar_w)));
    fill_rect(img, x, by + bar_h, x + std::max(1, s.text / 2), by + bar_h + s.pad, kText);
    const std::string label =
        std::abs(d - o.max_depth_m) < 1e-3f * o.max_depth_m ? far_label : format_number(d);
    const int lw = text_width(label, s.text);
    const int lx = std::clamp(x - lw / 2, x0 + s.text, x0 + w - s.text - lw);
    draw_text(img, lx, by + bar_h + s.pad + s.text, label, kText, s.text);
  }
  return {x0, y0, x0 + w, y0 + h};
}

Rect draw_header(Image8& img, const std::string& text, const Style& s) {
  const int w = text_width(text, s.text) + 2 * s.pad, h = text_height(s.text) + 2 * s.pad;
  panel(img, s.pad, s.pad, s.pad + w, s.pad + h);
  draw_text(img, 2 * s.pad, 2 * s.pad, text, kText, s.text);
  return {s.pad, s.pad, s.pad + w, s.pad + h};
}

// ---------------------------------------------------------------- bird's-eye view

void draw_bev_box(Image8& img, const BevView& view, const Box3& b, Rgb colour, const Style& s) {
  const double c = std::cos(b.yaw), sn = std::sin(b.yaw);
  // Corners in the README's order 0:(+,+) 1:(+,-) 2:(-,-) 3:(-,+) of (l/2, w/2) in the box
  // frame; 0-1 is the front edge (the +heading side).
  float u[4], v[4];
  const double sx[4] = {1, 1, -1, -1}, sy[4] = {1, -1, -1, 1};
  for (int k = 0; k < 4; ++k) {
    const double lx = sx[k] * b.l / 2, ly = sy[k] * b.w / 2;
    const float x = float(b.x + c * lx - sn * ly), y = float(b.y + sn * lx + c * ly);
    u[k] = view.u(x, y);
    v[k] = view.v(x, y);
  }
  // A dark halo under the edges keeps a box visible over points of its own colour.
  const float width = std::max(1.5f, 2.0f * s.f), halo = 2.0f * std::max(1.0f, s.f);
  for (int k = 0; k < 4; ++k) {
    const int n = (k + 1) % 4;
    draw_line(img, u[k], v[k], u[n], v[n], (k == 0 ? 2.0f * width : width) + halo, kPanel, 0.7f);
  }
  const Rgb edge = mix(colour, kWhite, 0.25f);
  for (int k = 1; k < 4; ++k) {
    const int n = (k + 1) % 4;
    draw_line(img, u[k], v[k], u[n], v[n], width, edge);
  }
  draw_line(img, u[0], v[0], u[1], v[1], 2.0f * width, mix(colour, kWhite, 0.65f));
}

// A small triangle at the sensor, pointing up (forward).
void draw_sensor_marker(Image8& img, const BevView& view, const Style& s) {
  const float cx = 0.5f * float(view.size_px), cy = cx;
  const float r = 7.0f * s.f, wd = std::max(1.5f, 1.5f * s.f);
  const float lx = cx - 0.7f * r, rx = cx + 0.7f * r, by = cy + 0.7f * r;
  draw_line(img, cx, cy - r, lx, by, wd, kWhite);
  draw_line(img, cx, cy - r, rx, by, wd, kWhite);
  draw_line(img, lx, by, rx, by, wd, kWhite);
}

void draw_grid(Image8& img, const BevView& view, const PictureOptions& o, const Style& s) {
  const float c = 0.5f * float(view.size_px);
  draw_line(img, c, 0, c, float(view.size_px), 1.0f, kGrid, 0.6f);
  draw_line(img, 0, c, float(view.size_px), c, 1.0f, kGrid, 0.6f);
  const float reach = o.bev_range_m * std::sqrt(2.0f);  // the corners
  for (int k = 1; float(k) * 10.0f < reach; ++k) {
    const float r = float(k) * 10.0f * view.px_per_m;
    draw_ring(img, c, c, r, 1.0f, kGrid);
    // Labels on the diagonal towards the bottom right, away from the forward view.
    const float a = 0.70710678f * r;
    const std::string label = std::to_string(k * 10) + " m";
    const int x = static_cast<int>(c + a) + 3, y = static_cast<int>(c + a) + 2;
    if (x + text_width(label, s.text) < img.width && y + text_height(s.text) < img.height)
      draw_text(img, x, y, label, kGridText, s.text);
  }
}

void draw_scale_bar(Image8& img, const BevView& view, const Style& s) {
  const int len = static_cast<int>(std::lround(10.0f * view.px_per_m));
  const int th = text_height(s.text);
  const int x0 = 3 * s.pad, y1 = img.height - 3 * s.pad;
  const int bar = std::max(2, s.text);
  panel(img, x0 - s.pad, y1 - th - 3 * s.pad - 3 * bar,
        x0 + std::max(len, text_width("10 m", s.text)) + s.pad, y1 + s.pad);
  fill_rect(img, x0, y1 - bar, x0 + len, y1, kText);
  fill_rect(img, x0, y1 - 3 * bar, x0 + bar, y1, kText);
  fill_rect(img, x0 + len - bar, y1 - 3 * bar, x0 + len, y1, kText);
  draw_text(img, x0, y1 - 3 * bar - s.pad - th, "10 m", kText, s.text);
}

struct LegendEntry {
  enum class Icon { small_disc, large_disc, box };
  Rgb colour;
  std::string text;
  Icon icon = Icon::large_disc;
};

void draw_legend(Image8& img, const std::vector<LegendEntry>& entries, const std::string& title,
                 const Style& s) {
  const int th = text_height(s.text), row = th + s.pad;
  int w = text_width(title, s.text);
  for (const LegendEntry& e : entries) w = std::max(w, th + s.pad + text_width(e.text, s.text));
  w += 2 * s.pad;
  const int h = 2 * s.pad + row * static_cast<int>(entries.size() + 1);
  panel(img, s.pad, s.pad, s.pad + w, s.pad + h);
  const int x = 2 * s.pad;
  int y = 2 * s.pad;
  draw_text(img, x, y, title, kText, s.text);
  y += row;
  for (const LegendEntry& e : entries) {
    // The glyph box's centre, nudged up to the middle of the capitals (7 of 9 rows).
    const float cx = float(x) + 0.5f * float(th), cy = float(y) + 0.39f * float(th);
    const float r = 0.33f * float(th);
    switch (e.icon) {
      case LegendEntry::Icon::small_disc:
        fill_disc(img, cx, cy, 0.5f * r, e.colour);
        break;
      case LegendEntry::Icon::large_disc:
        fill_disc(img, cx, cy, r, e.colour);
        break;
      case LegendEntry::Icon::box: {
        const float wd = std::max(1.5f, 0.12f * float(th));
        draw_line(img, cx - r, cy - r, cx + r, cy - r, 2.0f * wd, mix(e.colour, kWhite, 0.65f));
        draw_line(img, cx + r, cy - r, cx + r, cy + r, wd, e.colour);
        draw_line(img, cx + r, cy + r, cx - r, cy + r, wd, e.colour);
        draw_line(img, cx - r, cy + r, cx - r, cy - r, wd, e.colour);
        break;
      }
    }
    draw_text(img, x + th + s.pad, y, e.text, kText, s.text);
    y += row;
  }
}

}  // namespace

BevView bev_view(const io::FrameCalib& calib, const PictureOptions& options) {
  check_options(options);
  BevView view;
  view.size_px = options.bev_size_px;
  view.px_per_m = float(options.bev_size_px) / (2.0f * options.bev_range_m);
  switch (options.bev_up) {
    case BevUp::plus_x:
      view.up_is_x = true;
      break;
    case BevUp::plus_y:
      view.up_is_x = false;
      break;
    case BevUp::automatic:
      view.up_is_x = calib.dataset != "nuscenes";
      break;
  }
  return view;
}

Image8 draw_camera_picture(const PictureInputs& in, std::size_t camera,
                           const PictureOptions& options) {
  check_options(options);
  check_inputs(in);
  if (camera >= in.cameras.size())
    detail::fail("pictures: camera index ", camera, " outside [0, ", in.cameras.size(), ")");
  const RigCamera& cam = in.cameras[camera];
  const ImageSize picture = picture_size(cam.size, options);
  Image8 img = camera_background(in, camera, picture, options);
  const Style s = style_for(picture);
  // Camera pixel coordinates to picture coordinates (1 unless the picture is downscaled).
  const float sx = float(picture.width) / float(cam.size.width);
  const float sy = float(picture.height) / float(cam.size.height);

  // Detections of this camera by priority: descending score, then list order. Masks are
  // drawn lowest priority first, so that the best ends on top, and labelled best first.
  std::vector<std::size_t> dets;
  for (std::size_t i = 0; i < in.detections.size(); ++i)
    if (static_cast<std::size_t>(in.detections[i].camera) == camera) dets.push_back(i);
  std::stable_sort(dets.begin(), dets.end(), [&](std::size_t a, std::size_t b) {
    return in.detections[a].score > in.detections[b].score;
  });
  const std::vector<std::size_t> dets_bottom_up(dets.rbegin(), dets.rend());
  std::vector<InstanceMask> scaled(picture == cam.size ? 0 : in.detections.size());
  for (const std::size_t i : dets)
    if (!scaled.empty()) scaled[i] = downscale_mask(in.detections[i].mask, picture);
  const auto mask_of = [&](std::size_t i) -> const InstanceMask& {
    return scaled.empty() ? in.detections[i].mask : scaled[i];
  };
  for (const std::size_t i : dets_bottom_up)
    tint_mask(img, mask_of(i), class_colour(in.detections[i].class_id), 0.16f);

  // Far points first, so that near ones stay on top; equal depths by point index.
  ProjectionBuffer<float> proj;
  project_points<StandardPixels>(in.cloud, in.cameras.subspan(camera, 1),
                                 std::span<ProjectionBuffer<float>>(&proj, 1));
  std::vector<std::size_t> order(proj.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (proj[a].depth != proj[b].depth) return proj[a].depth > proj[b].depth;
    return proj[a].index < proj[b].index;
  });
  for (const std::size_t k : order) {
    const ProjectedPoint<float>& p = proj[k];
    fill_disc(img, p.u * sx, p.v * sy, s.point_radius, colour_map(p.depth / options.max_depth_m));
  }

  for (const std::size_t i : dets_bottom_up) {
    const Rgb colour = class_colour(in.detections[i].class_id);
    for_each_outline_pixel(mask_of(i), s.outline,
                           [&](int x, int y) { blend_pixel(img, x, y, colour); });
  }

  // Virtual points: rings with a faint dark rim, in generator order.
  std::size_t num_virtual = 0;
  for (std::size_t i = 0; i < in.out.virtual_points.size(); ++i) {
    const VirtualPoint<float>& vp = in.out.virtual_points[i];
    if (vp.camera < 0 || static_cast<std::size_t>(vp.camera) != camera) continue;
    ++num_virtual;
    const Rgb colour = class_colour(virtual_class(in, i));
    const float u = vp.uv.x() * sx, v = vp.uv.y() * sy;
    draw_ring(img, u, v, s.ring_radius + 0.5f * s.ring_width, s.ring_width, kPanel, 0.5f);
    draw_ring(img, u, v, s.ring_radius, s.ring_width, colour);
  }

  const std::string header = in.calib.cameras[camera].name + "   " + std::to_string(proj.size()) +
                             " lidar points   " + std::to_string(num_virtual) +
                             " virtual points   " + std::to_string(dets.size()) + " masks";
  std::vector<Rect> placed{draw_header(img, header, s), draw_depth_legend(img, options, s)};
  for (const std::size_t i : dets) {
    const Detection& d = in.detections[i];
    if (mask_of(i).empty()) continue;  // nowhere to put it
    char score[32];
    std::snprintf(score, sizeof score, " %.2f", double(d.score));
    const std::string name = d.class_id < in.classes.size() ? in.classes.name(d.class_id) : "?";
    draw_label(img, placed, mask_of(i).box(), name + score, class_colour(d.class_id), s);
  }
  return img;
}

Image8 draw_bev_picture(const PictureInputs& in, const PictureOptions& options) {
  const BevView view = bev_view(in.calib, options);
  check_inputs(in);
  Image8 img = make_canvas(view.size_px, view.size_px, kBevCanvas);
  const Style s = style_for({view.size_px, view.size_px});
  const float fb = float(view.size_px) / 1000.0f;  // mark sizes against a 1000 px view
  draw_grid(img, view, options, s);

  const PointCloudView& cloud = in.cloud;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3f p = cloud.xyz(i);
    fill_disc(img, view.u(p.x(), p.y()), view.v(p.x(), p.y()), std::max(0.8f, 0.9f * fb),
              kRealPoint, 0.5f);
  }

  std::vector<bool> present(static_cast<std::size_t>(in.classes.size()), false);
  const auto note = [&](int id) {
    if (id >= 0 && id < in.classes.size()) present[static_cast<std::size_t>(id)] = true;
  };
  const GeneratorOutput<float>& out = in.out;
  for (std::size_t k = 0; k < out.painted_index.size(); ++k) {
    const PointIndex idx = out.painted_index[k];
    if (idx < 0 || static_cast<std::size_t>(idx) >= cloud.size()) continue;
    int id = -1;
    if (out.painted_features.size() >= (k + 1) * out.feature_size())
      id = class_of_feature(out.painted_feature(k), out.num_classes);
    note(id);
    const Vec3f p = cloud.xyz(static_cast<std::size_t>(idx));
    fill_disc(img, view.u(p.x(), p.y()), view.v(p.x(), p.y()), std::max(1.0f, 1.3f * fb),
              class_colour(id));
  }
  for (std::size_t i = 0; i < out.virtual_points.size(); ++i) {
    const Vec3f& p = out.virtual_points[i].p_lidar;
    const int id = virtual_class(in, i);
    note(id);
    fill_disc(img, view.u(p.x(), p.y()), view.v(p.x(), p.y()), std::max(1.4f, 1.8f * fb),
              class_colour(id), 0.9f);
  }
  bool unknown_box = false;
  for (const Box3& b : in.boxes) {
    const std::optional<int> id = map_class(b.class_name, in.classes);
    if (id) note(*id);
    unknown_box = unknown_box || !id;
    draw_bev_box(img, view, b, id ? class_colour(*id) : kNoClassColour, s);
  }
  draw_sensor_marker(img, view, s);

  using Icon = LegendEntry::Icon;
  std::vector<LegendEntry> legend{{kRealPoint, "lidar point", Icon::small_disc}};
  if (!out.painted_index.empty()) legend.push_back({kText, "painted point", Icon::small_disc});
  if (!out.virtual_points.empty()) legend.push_back({kText, "virtual point", Icon::large_disc});
  if (!in.boxes.empty()) legend.push_back({kText, "3D box (front edge light)", Icon::box});
  for (int id = 0; id < in.classes.size(); ++id)
    if (present[static_cast<std::size_t>(id)])
      legend.push_back({class_colour(id), in.classes.name(id), Icon::large_disc});
  if (unknown_box) legend.push_back({kNoClassColour, "other class (box)", Icon::box});
  draw_legend(img, legend,
              std::string("bird's-eye view, up = lidar ") + (view.up_is_x ? "+x" : "+y"), s);
  draw_scale_bar(img, view, s);
  return img;
}

void stage_pictures(io::OutputTransaction& tx, const std::filesystem::path& dir,
                    const PictureInputs& in) {
  stage_pictures(tx, dir, in, PictureOptions{});
}

void stage_pictures(io::OutputTransaction& tx, const std::filesystem::path& dir,
                    const PictureInputs& in, const PictureOptions& options) {
  check_options(options);
  check_inputs(in);
  // Staging is serial (the transaction is not thread-safe); drawing and encoding each picture
  // into its own staged file are independent, so they may run in parallel. Every picture is a
  // function of the inputs only, so the bytes do not depend on the number of threads.
  const std::size_t n = in.cameras.size() + 1;  // the cameras, then the bird's-eye view
  std::vector<io::AtomicFile*> files;
  for (std::size_t c = 0; c < in.cameras.size(); ++c)
    files.push_back(&tx.stage(dir / (in.calib.cameras[c].name + ".png")));
  files.push_back(&tx.stage(dir / "bev.png"));
  const auto job = [&](std::size_t k) {
    const Image8 img =
        k < in.cameras.size() ? draw_camera_picture(in, k, options) : draw_bev_picture(in, options);
    write_png(*files[k], img);
  };
  std::size_t threads = options.threads > 0 ? static_cast<std::size_t>(options.threads)
                                            : std::max(1u, std::thread::hardware_concurrency());
  threads = std::min(threads, n);
  if (threads <= 1) {
    for (std::size_t k = 0; k < n; ++k) job(k);
    return;
  }
  // Worker w draws pictures w, w + threads, ...; all workers finish before the first error
  // (in picture order) is rethrown, so the transaction is never rolled back under a writer.
  std::vector<std::exception_ptr> errors(n);
  {
    std::vector<std::future<void>> workers;
    for (std::size_t w = 0; w < threads; ++w)
      workers.push_back(std::async(std::launch::async, [&, w] {
        for (std::size_t k = w; k < n; k += threads) {
          try {
            job(k);
          } catch (...) {
            errors[k] = std::current_exception();
          }
        }
      }));
    for (std::future<void>& f : workers) f.get();
  }
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace mvp::tools
