#pragma once
// VirtualPointGenerator: the paper's Algorithm 1 for one lidar sweep seen by several cameras.
//
//   1. project the sweep into every camera (camera/projection.hpp, pixel convention C);
//   2. gather each mask's frustum: the projections whose pixel (floor(u), floor(v)) the mask
//      contains, as the Frustum policy assigns them (generator/frustum.hpp);
//   3. paint the real points of every frustum with the detection's semantic feature
//      e = one-hot(class) || score, merged across masks and cameras (PaintMerge);
//   3b. if the Completion policy asks for it (UsesOcclusion, completion/occlusion.hpp): a coarse
//      z-buffer per camera over all of its projections, and the projections it shows hidden
//      from the camera are left out of that policy's frustums (painting is unchanged);
//   4. for each detection: the Completion policy may prune the frustum; a PixelIndex (ImageGrid
//      unless the Index parameter says otherwise) is built on it; the Sampler draws pixels from
//      the mask (detection d draws from its own stream SplitMix64::stream(seed, d)); each
//      sample gets a depth from the Completion policy and is unprojected by the camera model
//      into the lidar frame.
//      (With the `sweep` argument s of generate(), the stream is stream(seed, d, s).)
//
// Output order: cameras in rig order, inside a camera detections in list order, inside a
// detection samples in sampler order. Painted points ascend by input index.
//
// Memory: all scratch lives in GeneratorWorkspace and all results in GeneratorOutput, both owned
// by the caller and reused; after the first sweep of the largest size neither allocates. The
// generator itself is immutable: one generator may serve several threads, each with its own
// workspace and output. Inside one sweep, GeneratorConfig::threads > 1 runs steps 1, 2, 3b and
// 4 of different cameras in parallel (painting, step 3, stays serial after them); every output is
// bit for bit that of one thread. A warm workspace allocates nothing with threads either.
#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <memory>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

#include "mvp/camera/camera.hpp"
#include "mvp/camera/camera_model.hpp"
#include "mvp/camera/pixel_convention.hpp"
#include "mvp/camera/projection.hpp"
#include "mvp/completion/completion.hpp"
#include "mvp/completion/occlusion.hpp"
#include "mvp/core/compiler.hpp"
#include "mvp/core/detection.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/grow.hpp"
#include "mvp/core/helper_threads.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/core/random.hpp"
#include "mvp/generator/frustum.hpp"
#include "mvp/generator/output.hpp"
#include "mvp/index/image_grid.hpp"
#include "mvp/index/pixel_index.hpp"
#include "mvp/sampling/sampler.hpp"

namespace mvp {

// How a real point inside several masks (of one camera under AllMasks, or of several cameras)
// merges their features.
enum class PaintMerge {
  max,            // element-wise max of the features (the reference)
  highest_score,  // the feature of the highest-scoring detection (ties: lowest index)
};

struct GeneratorConfig {
  std::uint64_t seed = 0;
  int num_classes = 10;
  PaintMerge paint_merge = PaintMerge::max;
  // Neighbour search on pixel-snapped projections (floor(u) + centre) instead of the
  // continuous ones: the reference measures distances between integer pixels.
  bool snap_to_pixels = false;
  // Threads per sweep, parallel over cameras (at most one per camera): the caller plus
  // threads - 1 helpers, which the workspace starts on its first such sweep and keeps parked
  // between sweeps. The output is identical for every count; 0 counts as 1.
  unsigned threads = 1;
};

namespace detail {

// The 2^shift pixel cell of every in-image projection, row-major over `cols` cells a row. A
// loop of its own (with an AVX2 clone) so that it is vectorised; the candidate pass, which is
// not, then only reads the cells: nuScenes sweeps 1.02x (object) to 1.05x (nearest) faster
// than with the cells computed inside that pass.
template <int shift, class Scalar>
MVP_CLONES void cells_of(std::span<const ProjectedPoint<Scalar>> proj, int cols,
                         std::uint32_t* out) {
  const std::size_t n = proj.size();
  const ProjectedPoint<Scalar>* p = proj.data();
  for (std::size_t j = 0; j < n; ++j)
    out[j] = static_cast<std::uint32_t>((pixel_of_in_image(p[j].v) >> shift) * cols +
                                        (pixel_of_in_image(p[j].u) >> shift));
}

// One camera's scratch for steps 2-4.
template <class Scalar, class Index>
struct CameraScratch {
  std::vector<std::uint8_t> covered;        // per 32 px image cell: bit 0, some mask box
                                            // overlaps it; bit 1, some box's occlusion reach
  std::vector<std::uint32_t> candidates;    // projections in cells of bit 0, ascending
  std::vector<std::uint32_t> reached;       // projections in cells of bit 1 (UsesOcclusion)
  std::size_t num_reached = 0;              // ... the first num_reached of them
  std::vector<std::pair<int, int>> pixels;  // per candidate: (floor(u), floor(v))
  std::vector<std::uint32_t> cell_start;    // candidates bucketed by cell
  std::vector<std::uint32_t> cell_items;    // candidate slots
  std::vector<std::uint32_t> cells;         // per projection: its 32 px cell
  std::vector<std::uint32_t> cursor;        // counting-sort counts, then fill positions
  std::vector<std::uint8_t> owned;          // exclusive frustums: candidate taken
  std::vector<std::uint64_t> member_bits;   // one bit per candidate, all 0 between masks
  FrustumBuffers<Scalar> frustum;
  Index grid;
  std::vector<Vec2<Scalar>> samples;
  SamplerScratch sampler_scratch;
  CompletionScratch<Scalar> completion_scratch;
  CameraDepthBuffer<Scalar> depth_buffer;  // the occlusion step's z-buffer (UsesOcclusion only)
};

// What steps 2 and 4 of one camera leave for the serial steps after them.
template <class Scalar>
struct CameraResult {
  std::vector<std::size_t> frustum_offsets;          // per local detection, into frustum_members
  std::vector<std::uint32_t> frustum_members;        // projection indices, ascending per detection
  std::vector<VirtualPoint<Scalar>> virtual_points;  // with threads > 1 (else straight to out)
  SweepStats totals;  // this camera's share of the per-detection totals
};

// What a GeneratorWorkspace holds: the generator's scratch, reused from sweep to sweep.
template <class Scalar, class Index>
struct GeneratorBuffers {
  std::vector<ProjectionBuffer<Scalar>> projections;  // one per camera
  std::vector<std::uint32_t> detection_order;  // detection indices grouped by camera (stable)
  std::vector<std::size_t> camera_offsets;     // cameras + 1
  std::vector<std::size_t> cursor;             // counting-sort fill positions
  std::vector<CameraScratch<Scalar, Index>> workers;  // one, or one per camera (threads > 1)
  std::vector<CameraResult<Scalar>> cameras;          // one per camera
  std::unique_ptr<HelperThreads> pool;                // with threads > 1: threads - 1 helpers
  std::vector<std::size_t> part_non_finite;           // per part of a threaded sweep
  std::vector<std::int32_t> paint_slot;               // per input point: painted slot or -1
  std::vector<std::uint64_t> paint_bits;  // per input point, one bit: painted (0 between sweeps)
  std::vector<float> paint_features;      // per slot, K + 1 values (max merge)
  std::vector<std::int32_t> paint_best;   // per slot, best detection (highest-score merge)
  std::vector<PointIndex> paint_points;   // per slot, the input point
};

// Adds the totals that steps 2-4 count per detection.
inline void add_detection_totals(SweepStats& to, const SweepStats& from) {
  to.empty_frustums += from.empty_frustums;
  to.frustum_points += from.frustum_points;
  to.frustum_removed += from.frustum_removed;
  to.frustum_hidden += from.frustum_hidden;
  to.samples += from.samples;
  to.virtual_points += from.virtual_points;
  to.no_neighbor += from.no_neighbor;
  to.unproject_failed += from.unproject_failed;
}

struct GeneratorWorkspaceAccess;

}  // namespace detail

// The scratch of VirtualPointGenerator::generate, owned by the caller and reused across sweeps
// (one per thread). Opaque, like VoxelWorkspace: its buffers are the generator's business and
// may change with it. Index: the PixelIndex built over each frustum (ImageGrid unless the
// generator says otherwise).
template <class Scalar, PixelIndex<Scalar> Index = ImageGrid<Scalar>>
class GeneratorWorkspace {
 private:
  friend struct detail::GeneratorWorkspaceAccess;
  detail::GeneratorBuffers<Scalar, Index> b_;
};

namespace detail {
struct GeneratorWorkspaceAccess {
  template <class Scalar, class Index>
  static GeneratorBuffers<Scalar, Index>& of(GeneratorWorkspace<Scalar, Index>& ws) {
    return ws.b_;
  }
};
}  // namespace detail

template <CameraModel Model, class Sampler, class Completion, FrustumPolicy Frustum = AllMasks,
          PixelConvention Convention = StandardPixels,
          PixelIndex<typename Model::Scalar> Index = ImageGrid<typename Model::Scalar>>
requires MaskSampler<Sampler, typename Model::Scalar> &&
    DepthCompletion<Completion, typename Model::Scalar, Index>
class VirtualPointGenerator {
 public:
  using Scalar = typename Model::Scalar;
  using CameraType = Camera<Model>;
  using Workspace = GeneratorWorkspace<Scalar, Index>;

  explicit VirtualPointGenerator(Sampler sampler = {}, Completion completion = {},
                                 GeneratorConfig config = {})
      : sampler_(std::move(sampler)), completion_(std::move(completion)), config_(config) {
    if (config_.num_classes < 1)
      detail::fail("VirtualPointGenerator: num_classes = ", config_.num_classes, " (need >= 1)");
    if constexpr (UsesOcclusion<Completion>) completion_.occlusion.validate();
  }

  const Sampler& sampler() const { return sampler_; }
  const Completion& completion() const { return completion_; }
  const GeneratorConfig& config() const { return config_; }

  // Runs one sweep. `sweep` selects the random streams: detection d of sweep s samples with
  // SplitMix64::stream(config.seed, d, s), so a dataset run can give every sweep independent
  // samples under one seed (pass the sweep's index), or repeat a sweep exactly. Throws
  // mvp::Error for invalid detections (validate_detections), before any output is written.
  void generate(const PointCloudView& cloud, std::span<const CameraType> cameras,
                std::span<const Detection> detections, Workspace& workspace,
                GeneratorOutput<Scalar>& out, std::uint64_t sweep = 0) const {
    Buffers& ws = detail::GeneratorWorkspaceAccess::of(workspace);
    const int num_classes = config_.num_classes;
    validate_detections(
        detections, cameras.size(), [&](std::size_t c) { return cameras[c].size; }, num_classes);

    const std::size_t K1 = static_cast<std::size_t>(num_classes) + 1;
    out.num_classes = num_classes;
    out.virtual_points.clear();
    out.painted_index.clear();
    out.painted_features.clear();
    out.detection_stats.assign(detections.size(), DetectionStats{});
    out.camera_stats.assign(cameras.size(), CameraProjectionStats{});
    out.totals = SweepStats{};
    out.totals.input_points = cloud.size();
    out.totals.detections = detections.size();

    // Detections grouped by camera, list order inside a camera (counting sort).
    ws.camera_offsets.assign(cameras.size() + 1, 0);
    for (const Detection& d : detections)
      ws.camera_offsets[static_cast<std::size_t>(d.camera) + 1]++;
    for (std::size_t c = 0; c < cameras.size(); ++c)
      ws.camera_offsets[c + 1] += ws.camera_offsets[c];
    ws.detection_order.resize(detections.size());
    ws.cursor.assign(ws.camera_offsets.begin(), ws.camera_offsets.end() - 1);
    for (std::size_t i = 0; i < detections.size(); ++i)
      ws.detection_order[ws.cursor[static_cast<std::size_t>(detections[i].camera)]++] =
          static_cast<std::uint32_t>(i);

    // 1. Projection, then 2-4 per camera (frustums, occlusion z-buffer, completion and
    // sampling). A camera's results go to its own CameraResult; with one thread its virtual
    // points go straight to `out`.
    const std::size_t threads = std::min<std::size_t>(config_.threads, cameras.size());
    ws.projections.resize(cameras.size());
    // One scratch with one thread; with several, one per camera, so that a camera always
    // reuses its own buffers whichever thread runs it (a warm workspace stays allocation-free).
    ws.workers.resize(threads <= 1 ? 1 : cameras.size());
    ws.cameras.resize(cameras.size());
    const Scalar centre = Scalar(Convention::centre);
    auto order_of = [&](std::size_t c) {
      return std::span<const std::uint32_t>(ws.detection_order.data() + ws.camera_offsets[c],
                                            ws.camera_offsets[c + 1] - ws.camera_offsets[c]);
    };
    auto run_camera = [&](std::size_t c, detail::CameraScratch<Scalar, Index>& scratch,
                          std::vector<VirtualPoint<Scalar>>& points) {
      detail::CameraResult<Scalar>& r = ws.cameras[c];
      r.totals = SweepStats{};
      const std::span<const std::uint32_t> order = order_of(c);
      if (order.empty()) return;
      const ProjectionBuffer<Scalar>& proj = ws.projections[c];
      build_frustums(proj, cameras[c].size, detections, order, scratch, r);
      if constexpr (UsesOcclusion<Completion>)
        build_depth_buffer(proj, cameras[c].size, detections, order, scratch);
      generate_camera(c, cameras[c], proj, detections, order, centre, sweep, scratch, r, points,
                      out.detection_stats);
    };
    if (threads <= 1) {
      out.totals.non_finite_points = project_points<Convention, Model>(
          cloud, cameras, std::span<ProjectionBuffer<Scalar>>(ws.projections));
      for (std::size_t c = 0; c < cameras.size(); ++c)
        run_camera(c, ws.workers[0], out.virtual_points);
    } else {
      // Part t of `threads` projects the sweep into its own stretch of the rig (one pass over
      // the sweep per part); after a barrier the parts take cameras for steps 2-4 from a shared
      // counter, in rig order (cameras differ in work). The virtual points are then
      // concatenated in camera order, so the output does not depend on the thread count.
      if (!ws.pool || ws.pool->threads() != threads)
        ws.pool = std::make_unique<HelperThreads>(threads - 1);
      ws.part_non_finite.assign(threads, 0);
      std::atomic<std::size_t> next{0};
      std::atomic<bool> projected{true};
      PartBarrier barrier(threads);
      ws.pool->run([&](std::size_t t) {
        const std::size_t c0 = t * cameras.size() / threads,
                          c1 = (t + 1) * cameras.size() / threads;
        try {
          ws.part_non_finite[t] = project_points<Convention, Model>(
              cloud, cameras.subspan(c0, c1 - c0),
              std::span<ProjectionBuffer<Scalar>>(ws.projections).subspan(c0, c1 - c0));
        } catch (...) {
          projected.store(false, std::memory_order_relaxed);
          barrier.arrive_and_wait();  // the others must not wait for this part
          throw;
        }
        barrier.arrive_and_wait();
        if (!projected.load(std::memory_order_relaxed)) return;
        for (std::size_t c; (c = next.fetch_add(1, std::memory_order_relaxed)) < cameras.size();) {
          ws.cameras[c].virtual_points.clear();
          run_camera(c, ws.workers[c], ws.cameras[c].virtual_points);
        }
      });
      out.totals.non_finite_points = ws.part_non_finite[0];  // every part saw the whole sweep
      std::size_t total = 0;
      for (const auto& r : ws.cameras) total += r.virtual_points.size();
      out.virtual_points.reserve(total);
      for (const auto& r : ws.cameras)
        out.virtual_points.insert(out.virtual_points.end(), r.virtual_points.begin(),
                                  r.virtual_points.end());
    }
    for (std::size_t c = 0; c < cameras.size(); ++c) {
      out.camera_stats[c] = ws.projections[c].stats();
      out.totals.projections += ws.projections[c].size();
    }
    for (const auto& r : ws.cameras) detail::add_detection_totals(out.totals, r.totals);

    // 3. Painting, serial: the slot array is shared by all cameras.
    if (ws.paint_slot.size() < cloud.size()) ws.paint_slot.resize(cloud.size(), -1);
    if (ws.paint_bits.size() < (cloud.size() + 63) / 64)
      ws.paint_bits.resize((cloud.size() + 63) / 64);
    ws.paint_features.clear();
    ws.paint_best.clear();
    ws.paint_points.clear();
    for (std::size_t c = 0; c < cameras.size(); ++c)
      if (!order_of(c).empty())
        paint(ws.projections[c], detections, order_of(c), ws.cameras[c], ws, K1);
    finish_painting(cloud.size(), detections, ws, out, K1);
    // The semantic feature of every virtual point, one-hot(class) || score, in one pass.
    out.virtual_features.assign(out.virtual_points.size() * K1, 0.f);
    for (std::size_t i = 0; i < out.virtual_points.size(); ++i) {
      const Detection& d = detections[static_cast<std::size_t>(out.virtual_points[i].detection)];
      out.virtual_features[i * K1 + static_cast<std::size_t>(d.class_id)] = 1.f;
      out.virtual_features[i * K1 + K1 - 1] = d.score;
    }
  }

 private:
  using Buffers = detail::GeneratorBuffers<Scalar, Index>;

  // Frustum memberships of one camera: CSR over the camera's local detections (list order),
  // projection indices ascending (= ascending point index) inside each. The image is cut into
  // 32 x 32 pixel cells and the cells that some mask's bounding box overlaps are marked; a
  // pass over the projections keeps those in marked cells (the candidates: on the nuScenes
  // frame about a tenth of them; with the occlusion step, a pass over all of them keeps those
  // in the masks' reach and a second one takes the candidates from those), which are then
  // bucketed by cell (counting sort), so that each mask visits only the candidates of the cells
  // its box overlaps instead of every projection testing every mask. Under an exclusive policy
  // (FirstOwner) masks are visited in list order and a projection joins the first mask that
  // contains it.
  MVP_STAGE void build_frustums(const ProjectionBuffer<Scalar>& proj, ImageSize size,
                                std::span<const Detection> detections,
                                std::span<const std::uint32_t> order,
                                detail::CameraScratch<Scalar, Index>& ws,
                                detail::CameraResult<Scalar>& r) const {
    constexpr int shift = 5;  // 32-pixel cells
    const int cols = (size.width + (1 << shift) - 1) >> shift;
    const int rows = (size.height + (1 << shift) - 1) >> shift;
    const std::size_t n = proj.size();
    const std::size_t cells = static_cast<std::size_t>(cols) * static_cast<std::size_t>(rows);
    auto for_each_cell = [&](const PixelBox& box, auto&& f) {
      for (int cy = box.y0 >> shift; cy <= (box.y1 - 1) >> shift; ++cy)
        for (int cx = box.x0 >> shift; cx <= (box.x1 - 1) >> shift; ++cx)
          f(static_cast<std::size_t>(cy * cols + cx));
    };
    ws.covered.assign(cells, 0);
    for (const std::uint32_t det : order) {
      const PixelBox box = detections[det].mask.box();
      if (box.empty()) continue;
      for_each_cell(box, [&](std::size_t cell) { ws.covered[cell] |= 1; });
      if constexpr (UsesOcclusion<Completion>)
        for_each_cell(completion_.occlusion.reach(box, size),
                      [&](std::size_t cell) { ws.covered[cell] |= 2; });
    }
    // Candidates in ascending projection index (a branch-free append: every projection is
    // written, the count advances over the kept ones), then their pixels. For the occlusion
    // step, first the projections that its z-buffer needs, those in the masks' reach (on
    // nuScenes 15 % of them), so that its build does not scan them all; the candidates, in
    // the boxes and so in the reach, are then taken from those.
    // (Grown, never resized down: the next camera's larger size would re-initialise them.)
    detail::grow(ws.candidates, n);
    detail::grow(ws.cells, n);
    detail::cells_of<shift>(proj.points(), cols, ws.cells.data());
    const std::uint32_t* cell_at = ws.cells.data();
    std::size_t m = 0;
    if constexpr (UsesOcclusion<Completion>) {
      detail::grow(ws.reached, n);
      std::size_t reached = 0;
      for (std::size_t j = 0; j < n; ++j) {
        ws.reached[reached] = static_cast<std::uint32_t>(j);
        reached += ws.covered[cell_at[j]] >> 1;
      }
      ws.num_reached = reached;
      for (std::size_t i = 0; i < reached; ++i) {
        ws.candidates[m] = ws.reached[i];
        m += ws.covered[cell_at[ws.reached[i]]] & 1;
      }
    } else {
      for (std::size_t j = 0; j < n; ++j) {
        ws.candidates[m] = static_cast<std::uint32_t>(j);
        m += ws.covered[cell_at[j]];
      }
    }
    detail::grow(ws.pixels, m);
    for (std::size_t i = 0; i < m; ++i)
      ws.pixels[i] = {pixel_of_in_image(proj[ws.candidates[i]].u),
                      pixel_of_in_image(proj[ws.candidates[i]].v)};
    // Candidate slots bucketed by cell; counts are 32-bit, as n < 2^32 (PointIndex).
    ws.cursor.assign(cells, 0);
    for (std::size_t i = 0; i < m; ++i) ws.cursor[cell_at[ws.candidates[i]]]++;
    ws.cell_start.resize(cells + 1);
    std::uint32_t at = 0;
    for (std::size_t c = 0; c < cells; ++c) {
      ws.cell_start[c] = at;
      at += std::exchange(ws.cursor[c], at);
    }
    ws.cell_start[cells] = at;
    detail::grow(ws.cell_items, m);
    for (std::size_t i = 0; i < m; ++i)
      ws.cell_items[ws.cursor[cell_at[ws.candidates[i]]]++] = static_cast<std::uint32_t>(i);
    if constexpr (Frustum::exclusive) ws.owned.assign(m, 0);
    ws.member_bits.assign((m + 63) / 64, 0);

    // A mask's members come from several cells; they are put in ascending order through a
    // bitmap over the candidate slots (ascending with the projection index; each slot is in
    // one cell, so it is met at most once per mask): set their bits, then scan the words
    // between the smallest and the largest, clearing them. That replaced a std::sort per mask
    // (docs/BENCHMARKS.md).
    r.frustum_offsets.resize(order.size() + 1);
    r.frustum_members.clear();
    for (std::size_t k = 0; k < order.size(); ++k) {
      r.frustum_offsets[k] = r.frustum_members.size();
      const InstanceMask& mask = detections[order[k]].mask;
      const PixelBox box = mask.box();
      if (box.empty()) continue;
      std::uint32_t lo = std::numeric_limits<std::uint32_t>::max(), hi = 0;
      for_each_cell(box, [&](std::size_t cell) {
        for (std::uint32_t i = ws.cell_start[cell]; i < ws.cell_start[cell + 1]; ++i) {
          const std::uint32_t slot = ws.cell_items[i];
          if constexpr (Frustum::exclusive)
            if (ws.owned[slot]) continue;
          if (!mask.contains(ws.pixels[slot].first, ws.pixels[slot].second)) continue;
          ws.member_bits[slot / 64] |= std::uint64_t{1} << (slot % 64);
          lo = std::min(lo, slot);
          hi = std::max(hi, slot);
          if constexpr (Frustum::exclusive) ws.owned[slot] = 1;
        }
      });
      if (lo > hi) continue;
      for (std::uint32_t w = lo / 64; w <= hi / 64; ++w) {
        for (std::uint64_t bits = ws.member_bits[w]; bits != 0; bits &= bits - 1)
          r.frustum_members.push_back(
              ws.candidates[w * 64 + static_cast<std::uint32_t>(std::countr_zero(bits))]);
        ws.member_bits[w] = 0;
      }
    }
    r.frustum_offsets[order.size()] = r.frustum_members.size();
  }

  // The occlusion step's z-buffer of one camera, over the region of its masks.
  MVP_STAGE void build_depth_buffer(
      const ProjectionBuffer<Scalar>& proj, ImageSize size, std::span<const Detection> detections,
      std::span<const std::uint32_t> order,
      detail::CameraScratch<Scalar, Index>& ws) const requires UsesOcclusion<Completion> {
    PixelBox region;
    for (const std::uint32_t det : order) {
      const PixelBox b = detections[det].mask.box();
      if (b.empty()) continue;
      region = region.empty() ? b
                              : PixelBox{std::min(region.x0, b.x0), std::min(region.y0, b.y0),
                                         std::max(region.x1, b.x1), std::max(region.y1, b.y1)};
    }
    ws.depth_buffer.build(proj.points(),
                          std::span<const std::uint32_t>(ws.reached.data(), ws.num_reached), size,
                          region, completion_.occlusion);
  }

  MVP_STAGE void paint(const ProjectionBuffer<Scalar>& proj, std::span<const Detection> detections,
                       std::span<const std::uint32_t> order, const detail::CameraResult<Scalar>& r,
                       Buffers& ws, std::size_t K1) const {
    for (std::size_t k = 0; k < order.size(); ++k) {
      const std::uint32_t det = order[k];
      const Detection& d = detections[det];
      for (std::size_t m = r.frustum_offsets[k]; m < r.frustum_offsets[k + 1]; ++m) {
        const PointIndex p = proj[r.frustum_members[m]].index;
        std::int32_t& slot = ws.paint_slot[static_cast<std::size_t>(p)];
        if (slot < 0) {
          ws.paint_bits[static_cast<std::size_t>(p) / 64] |= std::uint64_t{1}
                                                             << (static_cast<std::size_t>(p) % 64);
          slot = static_cast<std::int32_t>(ws.paint_points.size());
          ws.paint_points.push_back(p);
          ws.paint_best.push_back(static_cast<std::int32_t>(det));
          ws.paint_features.resize(ws.paint_features.size() + K1, 0.f);
          if (config_.paint_merge == PaintMerge::max) {
            // The merge below with the zeros just written, without reading them back: a load
            // right after the fill's wide stores waited for them (most of painting's time).
            float* f = ws.paint_features.data() + static_cast<std::size_t>(slot) * K1;
            f[d.class_id] = 1.f;
            f[K1 - 1] = std::max(0.f, d.score);
          }
          continue;
        } else if (config_.paint_merge == PaintMerge::highest_score) {
          std::int32_t& best = ws.paint_best[static_cast<std::size_t>(slot)];
          const float s = detections[static_cast<std::size_t>(best)].score;
          if (d.score > s || (d.score == s && static_cast<std::int32_t>(det) < best))
            best = static_cast<std::int32_t>(det);
        }
        if (config_.paint_merge == PaintMerge::max) {
          float* f = ws.paint_features.data() + static_cast<std::size_t>(slot) * K1;
          f[d.class_id] = 1.f;
          f[K1 - 1] = std::max(f[K1 - 1], d.score);
        }
      }
    }
  }

  MVP_STAGE void finish_painting(std::size_t n, std::span<const Detection> detections, Buffers& ws,
                                 GeneratorOutput<Scalar>& out, std::size_t K1) const {
    // Scanning the bitmap of painted points yields ascending indices without a sort (and reads
    // 1 bit per input point instead of the 4 bytes of its slot); bitmap and slots are reset on
    // the way. The outputs are sized once and written in place (no per-point push_back).
    const std::size_t m = ws.paint_points.size();
    out.painted_index.resize(m);
    out.painted_features.resize(m * K1, 0.f);
    std::size_t k = 0;
    for (std::size_t w = 0; w < (n + 63) / 64 && k < m; ++w)
      for (std::uint64_t bits = std::exchange(ws.paint_bits[w], 0); bits != 0; bits &= bits - 1) {
        const std::size_t i = w * 64 + static_cast<std::size_t>(std::countr_zero(bits));
        const std::int32_t slot = std::exchange(ws.paint_slot[i], -1);
        out.painted_index[k] = static_cast<PointIndex>(i);
        float* dst = out.painted_features.data() + k * K1;
        if (config_.paint_merge == PaintMerge::max) {
          const float* f = ws.paint_features.data() + static_cast<std::size_t>(slot) * K1;
          std::copy(f, f + K1, dst);
        } else {
          const Detection& d =
              detections[static_cast<std::size_t>(ws.paint_best[static_cast<std::size_t>(slot)])];
          dst[static_cast<std::size_t>(d.class_id)] = 1.f;
          dst[K1 - 1] = d.score;
        }
        ++k;
      }
    out.totals.painted_points = out.painted_index.size();
  }

  MVP_STAGE void generate_camera(std::size_t c, const CameraType& camera,
                                 const ProjectionBuffer<Scalar>& proj,
                                 std::span<const Detection> detections,
                                 std::span<const std::uint32_t> order, Scalar centre,
                                 std::uint64_t sweep, detail::CameraScratch<Scalar, Index>& ws,
                                 detail::CameraResult<Scalar>& r,
                                 std::vector<VirtualPoint<Scalar>>& points,
                                 std::span<DetectionStats> stats) const {
    const Rigid3<Scalar> lidar_from_cam = camera.cam_from_lidar.inverse();
    for (std::size_t k = 0; k < order.size(); ++k) {
      const std::uint32_t det = order[k];
      const Detection& d = detections[det];
      DetectionStats& st = stats[det];
      st.mask_pixels = d.mask.num_pixels();

      FrustumBuffers<Scalar>& f = ws.frustum;
      f.clear();
      for (std::size_t m = r.frustum_offsets[k]; m < r.frustum_offsets[k + 1]; ++m) {
        const ProjectedPoint<Scalar>& p = proj[r.frustum_members[m]];
        if constexpr (UsesOcclusion<Completion>)
          if (ws.depth_buffer.hidden(p.u, p.v, p.depth)) {
            st.frustum_hidden++;
            continue;
          }
        if (config_.snap_to_pixels)
          f.uv.emplace_back(Scalar(pixel_of_in_image(p.u)) + centre,
                            Scalar(pixel_of_in_image(p.v)) + centre);
        else
          f.uv.emplace_back(p.u, p.v);
        f.depth.push_back(p.depth);
        f.index.push_back(p.index);
      }
      st.frustum_points = f.size() + st.frustum_hidden;
      st.frustum_removed = st.frustum_hidden +
                           detail::prepare_frustum(completion_, f, d.mask, ws.completion_scratch);
      r.totals.frustum_points += st.frustum_points;
      r.totals.frustum_removed += st.frustum_removed;
      r.totals.frustum_hidden += st.frustum_hidden;
      if (f.size() == 0) {
        st.empty_frustum = true;
        r.totals.empty_frustums++;
        continue;
      }
      ws.grid.build(std::span<const Vec2<Scalar>>(f.uv));
      const FrustumView<Scalar> view(f);

      ws.samples.clear();
      SplitMix64 rng = SplitMix64::stream(config_.seed, det, sweep);
      sampler_.sample(d.mask, det, centre, rng, ws.sampler_scratch, ws.samples);
      st.samples = ws.samples.size();
      r.totals.samples += st.samples;

      for (const Vec2<Scalar>& uv : ws.samples) {
        const auto est = completion_.estimate(view, ws.grid, uv, ws.completion_scratch);
        if (!est) {
          st.no_neighbor++;
          continue;
        }
        const auto p_cam = camera.model.unproject(uv, est->depth);
        if (!p_cam) {
          st.unproject_failed++;
          continue;
        }
        points.push_back(VirtualPoint<Scalar>{
            lidar_from_cam * *p_cam, uv, est->depth, est->pixel_distance, est->source,
            static_cast<std::int32_t>(c), static_cast<std::int32_t>(det)});
        st.virtual_points++;
      }
      r.totals.virtual_points += st.virtual_points;
      r.totals.no_neighbor += st.no_neighbor;
      r.totals.unproject_failed += st.unproject_failed;
    }
  }

  Sampler sampler_;
  Completion completion_;
  GeneratorConfig config_;
};

}  // namespace mvp
