#include "dataset/sweep_worker.hpp"

#include <time.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <system_error>

#include "app/frame.hpp"
#include "app/image_io.hpp"
#include "app/outputs.hpp"
#include "app/timing.hpp"
#include "mvp/core/error.hpp"
#include "mvp/generator/layout.hpp"
#include "mvp/io/npy_dict.hpp"

namespace mvp::tools {

namespace fs = std::filesystem;

namespace {

// Reads a whole detections file into `text`; false if it does not exist (no detections).
bool read_detections_file(const fs::path& path, std::string& text) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (status.type() == fs::file_type::not_found) return false;
  if (status.type() != fs::file_type::regular)
    detail::fail(path.string(), ": not a regular file (a detections file was expected)");
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) detail::fail(path.string(), ": cannot open detections file");
  const std::streamoff size = in.tellg();
  if (size < 0 || size > (std::streamoff{1} << 30))
    detail::fail(path.string(), ": size ", size, " bytes (at most 1 GiB)");
  text.resize(static_cast<std::size_t>(size));
  in.seekg(0);
  if (!in.read(text.data(), size)) detail::fail(path.string(), ": read failed");
  return true;
}

double thread_cpu_seconds() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

ManifestJson phase_json(const PhaseSeconds& p) {
  return {{"read", p.read}, {"decode", p.decode}, {"generate", p.generate}, {"write", p.write}};
}

// The reference's painted rows take x y z intensity: the first 4 fields.
constexpr std::size_t reference_point_fields = 4;

}  // namespace

SweepWorker::SweepWorker(const DatasetOptions& options, const SweepGenerator& generator,
                         const SweepSource& source)
    : options_(options),
      generator_(generator),
      source_(source),
      mode_(options.durability == Durability::file ? io::WriteMode::atomic
                                                   : io::WriteMode::atomic_unsynced) {
  const PolicyNames& n = generator.names();
  result_.depth = n.depth;
  result_.sampler = n.sampler;
  result_.frustum = n.frustum;
  result_.convention = n.convention;
}

ManifestRecord SweepWorker::process(std::size_t i, SweepSeconds& seconds) {
  ManifestRecord r;
  r.token = source_.token(i);
  r.lidar = source_.lidar(i);
  r.output = source_.output(i, options_.format);
  const auto t0 = std::chrono::steady_clock::now();
  try {
    run(i, r, seconds);
    r.status = "ok";
  } catch (const std::exception& e) {
    r.status = "failed";
    r.error = e.what();
  } catch (...) {
    r.status = "failed";
    r.error = "unknown error";
  }
  r.seconds = phase_json(seconds.wall);
  r.seconds["total"] = seconds_since(t0);
  r.cpu_seconds = phase_json(seconds.cpu);
  return r;
}

void SweepWorker::run(std::size_t i, ManifestRecord& r, SweepSeconds& s) {
  auto t = std::chrono::steady_clock::now();
  double cpu = thread_cpu_seconds();
  const auto lap = [&](double PhaseSeconds::*phase) {
    const auto now = std::chrono::steady_clock::now();
    const double now_cpu = thread_cpu_seconds();
    s.wall.*phase += std::chrono::duration<double>(now - t).count();
    s.cpu.*phase += now_cpu - cpu;
    t = now;
    cpu = now_cpu;
  };
  const SweepJob job = source_.job(i);
  io::read_lidar_bin(job.lidar_file.string(), job.lidar_fields, cloud_);
  lap(&PhaseSeconds::read);

  // Detections: one file per camera image; a missing file is an image without detections.
  DetectionSet set;
  std::vector<RigCamera> cameras;
  std::vector<std::string> camera_names;
  std::size_t missing_files = 0;
  for (std::size_t c = 0; c < job.cameras.size(); ++c) {
    const SweepCamera& cam = job.cameras[c];
    r.images[cam.name] = cam.image;
    ImageSize size = cam.size;
    const bool have = read_detections_file(cam.detections, text_);
    nlohmann::json list;
    if (have) {
      try {
        list = nlohmann::json::parse(text_);
      } catch (const nlohmann::json::exception& e) {
        detail::fail(cam.detections.string(), ": malformed JSON: ", e.what());
      }
    } else {
      missing_files++;
    }
    if (size.width == 0) {  // KITTI: the size from the image's header (PNG or JPEG)
      const ImageInfo info = read_image_info(cam.image_file);
      size = {info.width, info.height};
    }
    lap(&PhaseSeconds::read);
    if (have)
      append_coco_entries(list, cam.detections.string(), static_cast<int>(c), size,
                          options_.classes, float(options_.min_score), set, scratch_);
    const Pinhole<float> k = Pinhole<float>::from_K(cam.K.cast<float>());
    cameras.emplace_back(AnyModel<float>(k), cam.cam_from_lidar.cast<float>(), size);
    camera_names.push_back(cam.name);
    lap(&PhaseSeconds::decode);
  }
  order_detections(set);
  lap(&PhaseSeconds::decode);

  const PointCloudView cloud = cloud_.view();
  GeneratorOutput<float>& out = result_.out;
  generator_.generate(cloud, cameras, set.detections, sweep_id(job.token), workspace_, out);
  lap(&PhaseSeconds::generate);

  const fs::path target = options_.out / r.output;
  if (options_.format == OutputFormat::pkl) {
    const std::size_t m = out.virtual_points.size(), p = out.painted_index.size();
    const std::size_t vcols = virtual_rows(out, virtual_rows_);
    const std::size_t rcols =
        painted_rows(out, cloud, std::min(reference_point_fields, cloud.num_fields()), real_rows_);
    index_.assign(out.painted_index.begin(), out.painted_index.end());
    const io::NpyDictEntry entries[] = {
        io::npy_dict_entry("virtual_points", {m, vcols}, virtual_rows_),
        io::npy_dict_entry("real_points", {p, rcols}, real_rows_),
        io::npy_dict_entry("real_points_indice", {p}, index_)};
    io::AtomicFile f(target, mode_);
    io::write_npy_dict(f, entries);
    f.commit();
    r.bytes = fs::file_size(target);
  } else {
    fs::create_directories(target);
    io::OutputTransaction tx(mode_);
    const std::size_t painted = painted_fields(options_.pipeline, cloud.num_fields());
    stage_point_arrays(tx, target, out, cloud, painted);
    const OrderedJson params = {{"command", "dataset " + source_.dataset()},
                                {"token", job.token},
                                {"lidar", job.lidar},
                                {"sweep", sweep_id(job.token)},
                                {"seed", options_.pipeline.seed},
                                {"points_per_mask", options_.pipeline.points_per_mask},
                                {"parity", options_.pipeline.parity},
                                {"min_score", options_.min_score},
                                {"painted_fields", painted}};
    const OrderedJson summary = make_summary(params, result_, camera_names, set.detections,
                                             set.sources, options_.classes, &set);
    tx.write_file(target / "summary.json", summary.dump(1) + "\n");
    tx.commit();
    r.bytes = 0;
    for (const auto& e : fs::directory_iterator(target))
      if (e.is_regular_file() && e.path().filename().string().front() != '.')
        r.bytes += e.file_size();
  }
  lap(&PhaseSeconds::write);

  const SweepStats& st = out.totals;
  r.counts = {{"points", cloud.size()},
              {"cameras", job.cameras.size()},
              {"cameras_without_image", job.missing_cameras},
              {"detection_files_missing", missing_files},
              {"detections", set.detections.size()},
              {"skipped_low_score", set.skipped_low_score},
              {"skipped_unknown_class", set.skipped_unknown_class},
              {"skipped_empty_mask", set.skipped_empty},
              {"empty_frustums", st.empty_frustums},
              {"virtual_points", out.virtual_points.size()},
              {"painted_points", out.painted_index.size()},
              {"no_neighbor", st.no_neighbor},
              {"non_finite_points", st.non_finite_points}};
}

}  // namespace mvp::tools
