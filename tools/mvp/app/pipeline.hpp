#pragma once
// The tool's bridge from run-time options (strategy and sampler names) to the compile-time
// policies of mvp::VirtualPointGenerator. The names are those of the policy lists
// (completion/strategies.hpp, sampling/samplers.hpp); each listed policy is instantiated once
// here, over Camera<AnyModel<float>> so that one generator serves every camera model of a rig.
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mvp/camera/any_model.hpp"
#include "mvp/camera/camera.hpp"
#include "mvp/core/detection.hpp"
#include "mvp/core/point_cloud.hpp"
#include "mvp/generator/output.hpp"
#include "mvp/sampling/given.hpp"

namespace mvp::tools {

// The tool's camera: any model of camera/models.hpp, chosen per camera by calib.json.
using RigCamera = Camera<AnyModel<float>>;

// DepthStrategies' names, in list order.
const std::vector<std::string>& depth_strategy_names();
// "nearest, knn_idw, ..." and "uniform, stratified", for help texts.
std::string depth_strategy_list();
std::string sampler_list();

struct PipelineOptions {
  std::string depth = "object";     // one of depth_strategy_names(); the default: docs/ACCURACY.md
  std::string sampler = "uniform";  // one of MaskSamplers (ignored when samples are given)
  int points_per_mask = 50;
  bool pad = false;  // pad small masks to points_per_mask (the reference does)
  std::uint64_t seed = 0;
  std::uint64_t sweep = 0;
  bool parity = false;  // the reference preset (generator/parity.hpp)
  int num_classes = 10;
  double max_pixel_distance = std::numeric_limits<double>::infinity();
  std::optional<int> mask_border_px =
      std::nullopt;      // StrategyOptions::mask_border_px (unset: the default)
  unsigned threads = 1;  // GeneratorConfig::threads, 1..256: the output is the same for any
};

struct PipelineResult {
  GeneratorOutput<float> out;
  std::string depth, sampler, frustum, convention;  // what actually ran
  double seconds = 0;                               // generation only
};

// The policies that ran, by name.
struct PolicyNames {
  std::string depth, sampler, frustum, convention;
};

// Checks names and values (throws mvp::Error naming the option) without running anything.
void validate(const PipelineOptions& options);

// The fields of each input point that the painted rows carry (generator/layout.hpp
// painted_rows): all of them, or with parity the reference's x y z intensity.
std::size_t painted_fields(const PipelineOptions& options, std::size_t cloud_fields);

// Samples given as int32 rows (detection index, u, v) of integer pixels, unprojected at the
// pixel centre of the options' convention (parity: the integer pixel itself). Throws mvp::Error
// for a detection index outside [0, detections.size()) and for a pixel outside its detection's
// camera image (a pixel far outside would unproject to a point kilometres away).
GivenSamples<float> given_samples_from_rows(const PipelineOptions& options,
                                            std::span<const std::int32_t> rows,
                                            std::span<const Detection> detections,
                                            std::span<const RigCamera> cameras);

// The generator's scratch, kept warm between run_pipeline calls so that repeated sweeps do not
// allocate (the Python module keeps one per concurrent call). Use one per thread at a time.
class PipelineWorkspace {
 public:
  PipelineWorkspace();
  ~PipelineWorkspace();
  PipelineWorkspace(PipelineWorkspace&&) noexcept;
  PipelineWorkspace& operator=(PipelineWorkspace&&) noexcept;

 private:
  friend void run_pipeline(const PipelineOptions&, const PointCloudView&,
                           std::span<const RigCamera>, std::span<const Detection>,
                           const GivenSamples<float>*, PipelineResult&, PipelineWorkspace*);
  friend class SweepGenerator;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Runs the generator; `given` (may be null) replaces the sampler. `workspace` (may be null: a
// fresh one) is reused scratch; results do not depend on what it ran before.
void run_pipeline(const PipelineOptions& options, const PointCloudView& cloud,
                  std::span<const RigCamera> cameras, std::span<const Detection> detections,
                  const GivenSamples<float>* given, PipelineResult& result,
                  PipelineWorkspace* workspace = nullptr);

// The generator the options select, built once. It is immutable, so one may serve several
// threads, each with its own workspace and output (the dataset runner's jobs); a warm
// workspace and output allocate nothing per sweep. `sweep` selects the random streams.
class SweepGenerator {
 public:
  explicit SweepGenerator(const PipelineOptions& options);  // validates the options

  void generate(const PointCloudView& cloud, std::span<const RigCamera> cameras,
                std::span<const Detection> detections, std::uint64_t sweep,
                PipelineWorkspace& workspace, GeneratorOutput<float>& out) const;
  const PolicyNames& names() const { return names_; }

 private:
  std::function<void(const PointCloudView&, std::span<const RigCamera>, std::span<const Detection>,
                     std::uint64_t, PipelineWorkspace&, GeneratorOutput<float>&)>
      run_;
  PolicyNames names_;
};

}  // namespace mvp::tools
