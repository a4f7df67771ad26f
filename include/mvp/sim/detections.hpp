#pragma once
// Synthetic 2D detections from a rendered label image: one mvp::Detection per object that is
// visible in the camera (label image region of at least min_mask_pixels pixels), with
//   mask   exactly the object's label region (built in one pass over the image by
//          mvp::masks_from_label_image), then optionally, in this order, grown by
//          mask_dilation_px pixels (dilate_mask: a segmentation that bleeds over the object's
//          outline), shrunk by mask_erosion_px pixels (erode_mask: one that misses its rim) and
//          moved by mask_shift_px (shift_mask: one misaligned with the image, as a calibration
//          or timing error would); an object whose mask ends up empty is not detected;
//   score  0.3 + 0.6 (1 - exp(-visible_pixels / 3000)) + 0.1 u, strictly inside (0.3, 1.0):
//          larger and nearer objects score higher, u ~ U[0, 1) from
//          SplitMix64::stream(seed, object id, 16 + camera) so a score depends only on the
//          seed, the camera, the object and its visible area;
//   class  the object's class id.
// Detections of a camera come in descending score order (the order of the reference's mask
// lists), ties by increasing object id.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <span>
#include <vector>

#include "mvp/core/detection.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/mask.hpp"
#include "mvp/core/mask_builders.hpp"
#include "mvp/core/random.hpp"
#include "mvp/sim/image.hpp"

namespace mvp::sim {

// A whole-pixel image offset (right, down), pixels.
struct PixelShift {
  int dx = 0, dy = 0;
  friend bool operator==(const PixelShift&, const PixelShift&) = default;
};

struct DetectionConfig {
  int min_mask_pixels = 20;  // objects with fewer visible pixels are not detected
  int mask_dilation_px = 0;  // Chebyshev radius of the mask growth, pixels
  int mask_erosion_px = 0;   // Chebyshev radius of the mask shrinking, pixels
  PixelShift mask_shift_px;  // offset of every mask, pixels (after growth and shrinking)

  void validate() const {
    if (min_mask_pixels < 1)
      mvp::detail::fail("DetectionConfig: min_mask_pixels = ", min_mask_pixels, " (need >= 1)");
    if (mask_dilation_px < 0 || mask_dilation_px > 64)
      mvp::detail::fail("DetectionConfig: mask_dilation_px = ", mask_dilation_px, " (need 0..64)");
    if (mask_erosion_px < 0 || mask_erosion_px > 64)
      mvp::detail::fail("DetectionConfig: mask_erosion_px = ", mask_erosion_px, " (need 0..64)");
    for (const int d : {mask_shift_px.dx, mask_shift_px.dy})
      if (d < -64 || d > 64)
        mvp::detail::fail("DetectionConfig: mask_shift_px = (", mask_shift_px.dx, ", ",
                          mask_shift_px.dy, ") (each in -64..64)");
  }
};

// What the scene knows about a detection: which object it is and how many of its pixels are
// visible (before dilation).
struct DetectionTruth {
  std::int32_t object_id = -1;
  std::size_t visible_pixels = 0;
};

// The mask grown by `radius` pixels in the Chebyshev metric (a (2r+1) x (2r+1) square
// structuring element), clipped to the image.
inline InstanceMask dilate_mask(const InstanceMask& mask, int radius) {
  if (radius < 0) mvp::detail::fail("dilate_mask: radius = ", radius, " (need >= 0)");
  if (radius == 0 || mask.empty()) return mask;
  const ImageSize size = mask.image_size();
  const PixelBox b = mask.box();
  MaskBuilder out(size);
  std::vector<PixelRun> row;
  for (int y = std::max(0, b.y0 - radius); y < std::min(size.height, b.y1 + radius); ++y) {
    row.clear();
    for (int ys = std::max(b.y0, y - radius); ys <= std::min(b.y1 - 1, y + radius); ++ys)
      for (const PixelRun& r : mask.row_runs(ys))
        row.push_back({std::max(0, r.x_begin - radius), std::min(size.width, r.x_end + radius)});
    std::sort(row.begin(), row.end(),
              [](const PixelRun& p, const PixelRun& q) { return p.x_begin < q.x_begin; });
    PixelRun cur{0, 0};
    bool open = false;
    for (const PixelRun& r : row) {
      if (open && r.x_begin <= cur.x_end) {
        cur.x_end = std::max(cur.x_end, r.x_end);
        continue;
      }
      if (open) out.add_run(y, cur.x_begin, cur.x_end);
      cur = r;
      open = true;
    }
    if (open) out.add_run(y, cur.x_begin, cur.x_end);
  }
  return std::move(out).build();
}

// The mask shrunk by `radius` pixels in the Chebyshev metric: the pixels whose whole
// (2r+1) x (2r+1) square lies in the mask. Pixels beyond the image edge count as mask pixels
// (OpenCV's default border for erosion): an object cut by the image edge is not eaten from it.
inline InstanceMask erode_mask(const InstanceMask& mask, int radius) {
  if (radius < 0) mvp::detail::fail("erode_mask: radius = ", radius, " (need >= 0)");
  if (radius == 0 || mask.empty()) return mask;
  const ImageSize size = mask.image_size();
  const PixelBox b = mask.box();
  MaskBuilder out(size);
  // Row y keeps the intersection of the runs of rows y - r .. y + r (rows beyond the image
  // edge do not constrain), each run shrunk by r at ends that are not the image edge.
  std::vector<PixelRun> cur, next;
  const auto shrink = [&](const PixelRun& r) {
    return PixelRun{r.x_begin == 0 ? 0 : r.x_begin + radius,
                    r.x_end == size.width ? size.width : r.x_end - radius};
  };
  for (int y = b.y0; y < b.y1; ++y) {
    cur.clear();
    cur.push_back({0, size.width});
    for (int ys = y - radius; ys <= y + radius && !cur.empty(); ++ys) {
      if (ys < 0 || ys >= size.height) continue;
      next.clear();
      std::size_t i = 0;
      for (const PixelRun& raw : mask.row_runs(ys)) {  // both lists ascend: one merge pass
        const PixelRun r = shrink(raw);
        if (r.x_begin >= r.x_end) continue;
        while (i < cur.size() && cur[i].x_end <= r.x_begin) ++i;
        for (std::size_t j = i; j < cur.size() && cur[j].x_begin < r.x_end; ++j) {
          const PixelRun o{std::max(cur[j].x_begin, r.x_begin), std::min(cur[j].x_end, r.x_end)};
          if (o.x_begin < o.x_end) next.push_back(o);
        }
      }
      std::swap(cur, next);
    }
    for (const PixelRun& r : cur) out.add_run(y, r.x_begin, r.x_end);
  }
  return std::move(out).build();
}

// The mask moved by `shift` pixels, clipped to the image.
inline InstanceMask shift_mask(const InstanceMask& mask, PixelShift shift) {
  if (shift == PixelShift{} || mask.empty()) return mask;
  const ImageSize size = mask.image_size();
  MaskBuilder out(size);
  const PixelBox b = mask.box();
  for (int y = b.y0; y < b.y1; ++y) {
    const int yo = y + shift.dy;
    if (yo < 0 || yo >= size.height) continue;
    for (const PixelRun& r : mask.row_runs(y)) {
      const int x0 = std::max(0, r.x_begin + shift.dx),
                x1 = std::min(size.width, r.x_end + shift.dx);
      if (x0 < x1) out.add_run(yo, x0, x1);
    }
  }
  return std::move(out).build();
}

inline float synthetic_score(std::size_t visible_pixels, std::uint64_t seed, int camera,
                             std::int32_t object_id) {
  SplitMix64 rng = SplitMix64::stream(seed, static_cast<std::uint64_t>(object_id),
                                      16 + static_cast<std::uint64_t>(camera));
  const double s =
      0.3 + 0.6 * (1.0 - std::exp(-double(visible_pixels) / 3000.0)) + 0.1 * rng.uniform01();
  // Rounding to float must not reach the open interval's ends.
  return std::clamp(static_cast<float>(s), std::nextafter(0.3f, 1.f), std::nextafter(1.f, 0.f));
}

// Appends the detections of camera `camera` to `out` and their truth to `truth` (same order).
// object_class[i] is the class id of object i; label l > 0 of `labels` is object l - 1.
inline void detect_objects(const Image<std::uint16_t>& labels, int camera,
                           std::span<const int> object_class, const DetectionConfig& config,
                           std::uint64_t seed, std::vector<Detection>& out,
                           std::vector<DetectionTruth>& truth) {
  config.validate();
  std::vector<LabeledMask> masks =
      masks_from_label_image(labels.data(), labels.size, labels.stride());
  std::vector<Detection> dets;
  std::vector<DetectionTruth> info;
  for (LabeledMask& m : masks) {
    const auto object_id = static_cast<std::int32_t>(m.label) - 1;
    if (static_cast<std::size_t>(object_id) >= object_class.size())
      mvp::detail::fail("detect_objects: label ", m.label, " but only ", object_class.size(),
                        " objects");
    const std::size_t visible = m.mask.num_pixels();
    if (visible < static_cast<std::size_t>(config.min_mask_pixels)) continue;
    InstanceMask mask =
        shift_mask(erode_mask(dilate_mask(m.mask, config.mask_dilation_px), config.mask_erosion_px),
                   config.mask_shift_px);
    if (mask.empty()) continue;
    dets.push_back({camera, object_class[static_cast<std::size_t>(object_id)],
                    synthetic_score(visible, seed, camera, object_id), std::move(mask)});
    info.push_back({object_id, visible});
  }
  std::vector<std::size_t> order(dets.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (dets[a].score != dets[b].score) return dets[a].score > dets[b].score;
    return info[a].object_id < info[b].object_id;
  });
  for (std::size_t i : order) {
    out.push_back(std::move(dets[i]));
    truth.push_back(info[i]);
  }
}

}  // namespace mvp::sim
