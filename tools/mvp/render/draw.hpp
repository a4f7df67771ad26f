#pragma once
// Pictures of a generator run (PNG): per camera, the camera image (or a plain canvas) with the
// lidar points coloured by depth, the mask outlines and the virtual points; and a bird's-eye
// view of the real points (grey) and the virtual points (coloured by class), with the 3D boxes
// where the frame has them.
//
// Camera pictures (<camera name>.png, the camera's image size, or downscaled to at most
// max_picture_pixels with the aspect ratio kept, each picture pixel showing the camera pixel
// under its centre): the image file named by calib.json (cameras.<name>.file, relative to
// frame_dir; its size checked from its header before it is decoded), dimmed to `brightness`,
// or a dark canvas when frame_dir is empty or the file does not exist; in this order on top:
//   - a light tint of every mask in its class colour,
//   - every lidar point that projects into the image (StandardPixels, z > 0) as a filled disc
//     coloured by its camera-frame depth with colour_map(depth / max_depth_m), near = warm;
//     far points are drawn first, so that near ones stay on top (ties: by point index),
//   - the outline of every mask (mask pixels within `outline` pixels, Chebyshev distance, of a
//     pixel outside the mask or the image) in its class colour, lowest score first,
//   - the camera's virtual points as rings in their detection's class colour,
//   - per mask a label "class score" at the left edge of its bounding box: above it, else
//     inside its top, else below it, whichever first overlaps no other label and no legend
//     (best score placed first); labels with no free place are left out,
//   - a header (camera name and counts) and a depth legend (colour bar with metres).
//
// Bird's-eye view (bev.png, bev_size_px square): the lidar frame seen from above (+z towards
// the viewer), the sensor at the centre, covering [-bev_range_m, bev_range_m] on both axes.
// The "up" axis of the picture is the vehicle's forward axis: lidar +y for calib.dataset
// "nuscenes" (LIDAR_TOP: x right, y forward), lidar +x for every other dataset (KITTI's
// Velodyne: x forward, y left), unless bev_up says otherwise. With s = bev_size_px /
// (2 * bev_range_m) pixels per metre and S = bev_size_px, a lidar point (x, y) lands at the
// continuous pixel coordinate
//   up = +x:  (u, v) = (S/2 - s * y, S/2 - s * x)
//   up = +y:  (u, v) = (S/2 + s * x, S/2 - s * y)
// i.e. in pixel (floor(u), floor(v)); both are rotations (never mirror images) of the view
// from above. On a dark canvas: range rings every 10 m with labels, the real points as small
// translucent grey discs, the painted points in their class colour, the virtual points in
// their class colour (slightly larger), the boxes as rotated rectangles in their class colour
// (classes mapped with map_class; unknown ones grey) with the front edge (the +heading side)
// thicker and lighter, a marker for the sensor, a class legend and a 10 m scale bar.
//
// Class colours are class_colour(id) of raster.hpp. A painted point's class is the lowest
// class id with the largest one-hot value of its feature; a virtual point's class is its
// detection's. Output is a deterministic function of the inputs (no clock, no randomness;
// parallel encoding does not change any byte).
//
// Cost (docs/BENCHMARKS.md): drawing the 6 nuScenes cameras and the bird's-eye view takes about
// 0.25 s of one core, most of it decoding the JPEGs; encoding a 1600x900 PNG takes about 80 ms,
// so stage_pictures draws and encodes the pictures on up to `threads` threads. Each call
// allocates its pictures; this is output code, not the per-sweep path.
//
// Errors throw mvp::Error: an image file that exists but cannot be decoded, or whose size
// differs from calib.json (the message names the file); camera counts or sizes that differ
// between `calib` and `cameras`; invalid detections (validate_detections); bad options.
// Virtual points or painted indices that refer to no camera, detection or point are skipped.
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "app/frame.hpp"
#include "app/image_io.hpp"
#include "app/pipeline.hpp"
#include "mvp/camera/camera.hpp"
#include "mvp/core/detection.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/generator/output.hpp"
#include "mvp/io/atomic_file.hpp"

namespace mvp::tools {

struct PictureInputs {
  std::filesystem::path frame_dir;  // camera images are read from here (empty: plain canvas)
  const io::FrameCalib& calib;      // camera names and image files
  PointCloudView cloud;
  std::span<const RigCamera> cameras;
  std::span<const Detection> detections;
  const ClassList& classes;
  const GeneratorOutput<float>& out;
  std::span<const Box3> boxes;  // lidar frame; may be empty
};

// Which lidar axis points up in the bird's-eye view (see above).
enum class BevUp { automatic, plus_x, plus_y };

struct PictureOptions {
  float max_depth_m = 50;   // colour map range 0..max_depth_m metres (farther: the far colour)
  float brightness = 0.6f;  // camera images are dimmed to this, in [0, 1]
  float bev_range_m = 60;   // the bird's-eye view covers +-bev_range_m metres
  int bev_size_px = 1000;   // side of the square bird's-eye view, 64..8192
  BevUp bev_up = BevUp::automatic;
  int threads = 0;  // pictures drawn and encoded in parallel; 0: one per hardware thread
  // Camera pictures of more pixels are drawn downscaled to fit (see above), so that a huge
  // camera cannot make --draw allocate gigabytes: 2^24 (16 Mi) pixels, e.g. 5461 x 3072.
  std::int64_t max_picture_pixels = std::int64_t{1} << 24;
};

// The bird's-eye mapping of the options for this calibration.
struct BevView {
  int size_px = 0;
  float px_per_m = 0;
  bool up_is_x = true;  // up = +x (else up = +y)
  // Continuous pixel coordinate (u, v) of the lidar point (x, y).
  float u(float x, float y) const { return 0.5f * float(size_px) + px_per_m * (up_is_x ? -y : x); }
  float v(float x, float y) const { return 0.5f * float(size_px) - px_per_m * (up_is_x ? x : y); }
};
BevView bev_view(const io::FrameCalib& calib, const PictureOptions& options);

// The size of camera `cam`'s picture: cam itself, or the largest size with its aspect ratio
// (sides rounded down) within options.max_picture_pixels.
ImageSize picture_size(ImageSize cam, const PictureOptions& options);
// `mask` sampled at a smaller image size `to`: picture pixel (tx, ty) is in the result iff
// camera pixel (floor((tx + 0.5) * W / w), floor((ty + 0.5) * H / h)) is in `mask` (nearest
// neighbour; W x H the mask's image size, w x h = to, w <= W, h <= H).
InstanceMask downscale_mask(const InstanceMask& mask, ImageSize to);

// One picture, as an RGB image.
Image8 draw_camera_picture(const PictureInputs& in, std::size_t camera,
                           const PictureOptions& options = {});
Image8 draw_bev_picture(const PictureInputs& in, const PictureOptions& options = {});

// Stages <camera name>.png for every camera and bev.png into `dir`.
void stage_pictures(io::OutputTransaction& tx, const std::filesystem::path& dir,
                    const PictureInputs& in);
void stage_pictures(io::OutputTransaction& tx, const std::filesystem::path& dir,
                    const PictureInputs& in, const PictureOptions& options);

}  // namespace mvp::tools
