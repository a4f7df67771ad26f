// `mvp dataset` (tools/mvp/dataset/) on datasets made here in their real layouts
// (support/dataset_fixture.hpp): synthetic nuScenes scenes with a moving ego and sensors at
// their own rates, the real nuScenes frame of data/ wrapped into v1.0 tables, and the KITTI
// frames of data/. Checked against oracles written here, not against the code under test:
//   * the camera images used for every sweep equal the reference's rule, recomputed from the
//     JSON tables by this file's own implementation;
//   * virtual points lie on their objects in the global frame (boxes from the scene's truth),
//     and the check is shown to catch a timing error of a few tens of milliseconds;
//   * outputs load with NumPy as CenterPoint loads them, byte-identical to np.save, and equal
//     `mvp generate` on the same frame; the real nuScenes frame gives the data/ README's
//     verified per-camera point counts through the quaternion tables;
//   * shards (in-process, and through the Slurm script) union to the full run byte for byte;
//     runs killed with SIGKILL and rerun end with exactly the clean run's files;
//   * corrupt inputs fail only their sweeps; verify finds missing, damaged and unrun outputs;
//   * a Dask LocalCluster with 2 workers gives the single-process outputs byte for byte.
#include <doctest/doctest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "dataset/dataset.hpp"
#include "dataset/manifest.hpp"
#include "mvp/core/random.hpp"
#include "mvp/io/npy_dict.hpp"
#include "support/data.hpp"
#include "support/dataset_fixture.hpp"
#include "support/files.hpp"
#include "support/run_tool.hpp"

namespace fs = std::filesystem;
using Json = nlohmann::json;
using mvp::tools::DatasetOptions;
using mvp::tools::Durability;

namespace {

using mvp::test::shell_quote;
using mvp::test::slurp;
using mvp::test::TempDir;

// The datasets, made once per process.
struct Fixtures {
  TempDir dir{"dataset"};
  mvp::test::SimNuScenes sim;
  fs::path real_root, real_det, kitti_root, kitti_det;
  fs::path clean;  // a clean full run over sim
  Fixtures() {
    sim = mvp::test::make_sim_nuscenes(dir / "sim", {});
    real_root = dir / "real";
    real_det = dir / "real_det";
    mvp::test::make_real_nuscenes(real_root, mvp::test::nuscenes_frame(), real_det);
    kitti_root = dir / "kitti" / "training";
    kitti_det = dir / "kitti_det";
    mvp::test::make_kitti(kitti_root, mvp::test::data_dir() / "kitti", kitti_det);
  }
};

Fixtures& fixtures() {
  static Fixtures f;
  return f;
}

DatasetOptions sim_options(const fs::path& out) {
  const Fixtures& f = fixtures();
  DatasetOptions o;
  o.dataset = "nuscenes";
  o.root = f.sim.root;
  o.version = f.sim.version;
  o.detections = f.sim.detections;
  o.out = out;
  o.jobs = 2;
  o.durability = Durability::none;
  o.progress_interval_s = 0;
  return o;
}

const fs::path& clean_run() {
  Fixtures& f = fixtures();
  if (f.clean.empty()) {
    f.clean = f.dir / "clean";
    REQUIRE(mvp::tools::run_dataset(sim_options(f.clean)) == 0);
  }
  return f.clean;
}

// Every file under `dir` (hidden ones too) with its bytes; manifest/ left out.
std::map<std::string, std::string> tree(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).string();
    if (rel.rfind("manifest", 0) == 0) continue;
    if (e.is_regular_file()) files[rel] = slurp(e.path());
  }
  return files;
}

void require_same_tree(const fs::path& a, const fs::path& b) {
  const auto ta = tree(a), tb = tree(b);
  std::vector<std::string> only_a, only_b, differ;
  for (const auto& [k, v] : ta) {
    const auto it = tb.find(k);
    if (it == tb.end())
      only_a.push_back(k);
    else if (it->second != v)
      differ.push_back(k);
  }
  for (const auto& [k, v] : tb)
    if (!ta.count(k)) only_b.push_back(k);
  INFO(a.string() << " vs " << b.string() << ": " << only_a.size() << " only in the first (e.g. "
                  << (only_a.empty() ? "" : only_a[0]) << "), " << only_b.size()
                  << " only in the second (e.g. " << (only_b.empty() ? "" : only_b[0]) << "), "
                  << differ.size() << " differ (e.g. " << (differ.empty() ? "" : differ[0]) << ")");
  CHECK(ta.size() > 10);
  CHECK(only_a.empty());
  CHECK(only_b.empty());
  CHECK(differ.empty());
}

mvp::tools::ManifestState manifest(const fs::path& out, const std::string& shard = "shard-0-of-1") {
  return mvp::tools::read_manifest(out / "manifest" / (shard + ".jsonl"));
}

int python(const std::string& args) {
  REQUIRE_MESSAGE(std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") == 0,
                  "these checks need /usr/bin/python3 with numpy (apt-get install python3-numpy)");
  const auto r =
      mvp::test::run_command("/usr/bin/python3 " MVP_TESTS_DIR "/dataset_check.py " + args);
  MESSAGE(r.output);
  return r.status;
}

// ---- An independent reading of the tables (nlohmann DOM) and the reference's rules. ----

struct Table {
  std::map<std::string, Json> sample_data, ego_pose, calibrated, sensor, sample, scene;
  explicit Table(const fs::path& dir) {
    const auto load = [&](const char* name, std::map<std::string, Json>& into) {
      for (const Json& r : Json::parse(slurp(dir / name))) into[r["token"]] = r;
    };
    load("sample_data.json", sample_data);
    load("ego_pose.json", ego_pose);
    load("calibrated_sensor.json", calibrated);
    load("sensor.json", sensor);
    load("sample.json", sample);
    load("scene.json", scene);
  }
  std::string channel(const Json& sd) const {
    return sensor.at(calibrated.at(sd["calibrated_sensor_token"])["sensor_token"])["channel"];
  }
  const Json* key_frame(const std::string& sample_token, const std::string& ch) const {
    for (const auto& [t, r] : sample_data)
      if (r["sample_token"] == sample_token && r["is_key_frame"] && channel(r) == ch) return &r;
    return nullptr;
  }
  static Eigen::Isometry3d pose(const Json& r) {
    const Eigen::Quaterniond q(r["rotation"][0], r["rotation"][1], r["rotation"][2],
                               r["rotation"][3]);
    Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
    m.linear() = q.normalized().toRotationMatrix();
    m.translation() =
        Eigen::Vector3d(r["translation"][0], r["translation"][1], r["translation"][2]);
    return m;
  }
  // global_from_lidar of a lidar record.
  Eigen::Isometry3d global_from_sensor(const Json& sd) const {
    return pose(ego_pose.at(sd["ego_pose_token"])) *
           pose(calibrated.at(sd["calibrated_sensor_token"]));
  }
};

const std::vector<std::string> cameras = {"CAM_FRONT", "CAM_FRONT_RIGHT", "CAM_BACK_RIGHT",
                                          "CAM_BACK",  "CAM_BACK_LEFT",   "CAM_FRONT_LEFT"};

// token -> channel -> image filename, by the reference's rules (see io/nuscenes_sweeps.hpp's
// comment; this is a second implementation, over the raw JSON).
std::map<std::string, std::map<std::string, std::string>> expected_images(const Table& t,
                                                                          int sweeps) {
  std::vector<const Json*> samples;
  for (const auto& [tok, s] : t.sample) samples.push_back(&s);
  std::sort(samples.begin(), samples.end(), [](const Json* a, const Json* b) {
    if ((*a)["timestamp"] != (*b)["timestamp"]) return (*a)["timestamp"] < (*b)["timestamp"];
    return (*a)["token"] < (*b)["token"];
  });
  std::map<std::string, std::map<std::string, std::string>> out;
  for (const Json* s : samples) {
    const Json* lidar = t.key_frame((*s)["token"], "LIDAR_TOP");
    REQUIRE(lidar);
    for (int k = 0; k < sweeps && lidar; ++k) {
      const std::string tok = (*lidar)["token"];
      if (!out.count(tok)) {
        auto& images = out[tok];
        const long long t_lidar = (*lidar)["timestamp"];
        for (const std::string& ch : cameras) {
          const Json* cam = t.key_frame((*s)["token"], ch);
          if (!cam) continue;
          const Json* best = cam;
          long long best_diff = std::llabs(t_lidar - (*cam)["timestamp"].get<long long>());
          for (int step = 0; k > 0 && step < 6 && (*cam)["prev"] != ""; ++step) {
            cam = &t.sample_data.at((*cam)["prev"]);
            const long long diff = std::llabs(t_lidar - (*cam)["timestamp"].get<long long>());
            if (diff < best_diff) {
              best_diff = diff;
              best = cam;
            }
          }
          images[ch] = (*best)["filename"];
        }
      }
      lidar = (*lidar)["prev"] == "" ? nullptr : &t.sample_data.at((*lidar)["prev"]);
    }
  }
  return out;
}

void check_images(const fs::path& out, const Table& t, int sweeps) {
  const auto want = expected_images(t, sweeps);
  const auto got = manifest(out);
  CHECK(got.latest.size() == want.size());
  std::size_t checked = 0;
  for (const auto& [tok, images] : want) {
    const auto it = got.latest.find(tok);
    REQUIRE_MESSAGE(it != got.latest.end(), "sweep " << tok << " was not processed");
    const mvp::tools::ManifestRecord& r = it->second;
    CHECK(r.lidar == t.sample_data.at(tok)["filename"]);
    CHECK(r.images.size() == images.size());
    for (const auto& [ch, file] : images) {
      INFO(tok << " " << ch);
      CHECK(r.images.value(ch, std::string()) == file);
      ++checked;
    }
  }
  CHECK(checked == 6 * want.size());
}

// Share of virtual points inside (within `margin` m) a truth box of their class, in the global
// frame; `pose_of` gives global_from_lidar for a sweep's record.
template <class PoseOf>
double on_object_share(const fs::path& out, const Table& t, double margin, PoseOf pose_of,
                       std::size_t& points) {
  const Json truth = Json::parse(slurp(fixtures().sim.root / "truth.json"));
  std::size_t inside = 0;
  points = 0;
  for (const auto& [tok, r] : manifest(out).latest) {
    const Json& sd = t.sample_data.at(tok);
    const std::string scene = t.scene.at(t.sample.at(sd["sample_token"])["scene_token"])["name"];
    const Json* objects = nullptr;
    for (const Json& s : truth["scenes"])
      if (s["name"] == scene) objects = &s["objects"];
    REQUIRE(objects);
    const auto d = mvp::io::read_npy_dict(out / r.output);
    const auto v = d[0].template values<float>();
    const Eigen::Isometry3d g = pose_of(sd);
    for (std::size_t i = 0; i < d[0].shape[0]; ++i) {
      const float* row = v.data() + 14 * i;
      const Eigen::Vector3d p = g * Eigen::Vector3d(row[0], row[1], row[2]);
      const int cls = int(std::max_element(row + 3, row + 13) - (row + 3));
      bool in = false;
      for (const Json& o : *objects) {
        if (o["class_id"] != cls) continue;
        const Eigen::Vector3d dp =
            p - Eigen::Vector3d(o["centre"][0], o["centre"][1], o["centre"][2]);
        const double c = std::cos(o["yaw"].get<double>()), s = std::sin(o["yaw"].get<double>());
        const double lx = dp.x() * c + dp.y() * s, ly = -dp.x() * s + dp.y() * c;
        if (std::abs(lx) <= o["length"].get<double>() / 2 + margin &&
            std::abs(ly) <= o["width"].get<double>() / 2 + margin &&
            std::abs(dp.z()) <= o["height"].get<double>() / 2 + margin)
          in = true;
      }
      inside += in;
      ++points;
    }
  }
  return points ? double(inside) / double(points) : 0;
}

// Spawns the tool with `args` (output to /dev/null); returns the pid.
pid_t spawn_tool(const std::vector<std::string>& args) {
  const std::string tool = mvp::test::tool_path();
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(tool.c_str()));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    ::execv(tool.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

int wait_for(pid_t pid) {
  int st = 0;
  REQUIRE(::waitpid(pid, &st, 0) == pid);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -WTERMSIG(st);
}

std::vector<std::string> sim_args(const fs::path& out) {
  const Fixtures& f = fixtures();
  return {"dataset",
          "nuscenes",
          "--root",
          f.sim.root.string(),
          "--version",
          f.sim.version,
          "--detections",
          f.sim.detections.string(),
          "--out",
          out.string(),
          "--jobs",
          "2",
          "--progress-interval",
          "0"};
}

// sim_args without "dataset" and the trailing --jobs and --progress-interval (which the Slurm
// script and the Dask driver add), quoted for a shell. (Appends, not "literal" + std::string&&,
// on which GCC 12's -Wstringop-overflow misfires.)
std::string quoted_dataset_args(const std::vector<std::string>& a) {
  std::string s;
  for (std::size_t k = 1; k + 4 < a.size(); ++k) {
    s += ' ';
    s += shell_quote(a[k]);
  }
  return s;
}

void copy_tree(const fs::path& from, const fs::path& to) {
  fs::remove_all(to);
  fs::copy(from, to, fs::copy_options::recursive);
}

}  // namespace

TEST_CASE("dataset nuscenes: the camera images of every sweep follow the reference's rule") {
  const Table t(fixtures().sim.root / fixtures().sim.version);
  check_images(clean_run(), t, 10);
  // Per scene: lead 9 sweeps + key frame, then 9 + key frame: every lidar record once.
  const auto m = manifest(clean_run());
  CHECK(m.latest.size() == fixtures().sim.lidar_sweeps);
  for (const auto& [tok, r] : m.latest) {
    CHECK(r.status == "ok");
    CHECK(r.counts["detection_files_missing"] == 0);
    CHECK(r.counts["detections"].get<int>() > 20);
  }
  // With 15 sweeps the second key frame reaches back past the first one: those sweeps are
  // planned once, for the earlier sample, and the first key frame stays a key frame.
  TempDir out("dataset_sweeps15");
  DatasetOptions o = sim_options(out.path());
  o.sweeps = 15;
  REQUIRE(mvp::tools::run_dataset(o) == 0);
  check_images(out.path(), t, 15);
  // --sweeps 1: key frames only.
  TempDir key("dataset_sweeps1");
  o = sim_options(key.path());
  o.sweeps = 1;
  REQUIRE(mvp::tools::run_dataset(o) == 0);
  CHECK(manifest(key.path()).latest.size() == fixtures().sim.key_frames);
  check_images(key.path(), t, 1);
  // --scenes: only that scene's sweeps.
  TempDir one("dataset_scene");
  o = sim_options(one.path());
  o.scenes = {"scene-1001"};
  REQUIRE(mvp::tools::run_dataset(o) == 0);
  CHECK(manifest(one.path()).latest.size() == fixtures().sim.lidar_sweeps / 2);
}

TEST_CASE("dataset nuscenes: virtual points lie on their objects in the global frame") {
  const Table t(fixtures().sim.root / fixtures().sim.version);
  std::size_t points = 0;
  const double share = on_object_share(
      clean_run(), t, 0.2, [&](const Json& sd) { return t.global_from_sensor(sd); }, points);
  MESSAGE(points << " virtual points, " << 100 * share << "% within 0.2 m of a box of their class");
  CHECK(points > 50000);
  CHECK(share > 0.9);
  // The check sees a timing error: the same points placed with the ego pose of the CAM_FRONT
  // image used (up to ~40 ms away; 15 m/s, 0.3 rad/s) instead of the lidar's miss their objects.
  const auto m = manifest(clean_run());
  std::map<std::string, std::string> front_of;
  for (const auto& [tok, r] : m.latest) front_of[tok] = r.images["CAM_FRONT"];
  std::map<std::string, const Json*> by_file;
  for (const auto& [tok, r] : t.sample_data) by_file[r["filename"]] = &r;
  const double wrong = on_object_share(
      clean_run(), t, 0.2,
      [&](const Json& sd) {
        const Json& cam = *by_file.at(front_of.at(sd["token"]));
        return Table::pose(t.ego_pose.at(cam["ego_pose_token"])) *
               Table::pose(t.calibrated.at(sd["calibrated_sensor_token"]));
      },
      points);
  MESSAGE("with the CAM_FRONT image's ego pose: " << 100 * wrong << "%");
  CHECK(wrong < share - 0.15);
}

TEST_CASE("dataset nuscenes: outputs load with NumPy, byte-identical to np.save") {
  CHECK(python("load " + shell_quote(clean_run().string())) == 0);
}

TEST_CASE("dataset nuscenes: the real frame of data/ through the tables equals mvp generate") {
  const Fixtures& f = fixtures();
  TempDir out("dataset_real");
  DatasetOptions o = sim_options(out.path());
  o.root = f.real_root;
  o.version = "v1.0-mini";
  o.detections = f.real_det;
  REQUIRE(mvp::tools::run_dataset(o) == 0);
  const auto m = manifest(out.path());
  REQUIRE(m.latest.size() == 1);
  const mvp::tools::ManifestRecord& r = m.latest.begin()->second;
  CHECK(r.output ==
        "samples/LIDAR_TOP_VIRTUAL/"
        "n015-2018-07-24-11-22-45+0800__LIDAR_TOP__1532402927647951.pcd.bin.pkl.npy");
  CHECK(r.counts["points"] == 34688);

  // `mvp generate` with the same sweep id on the data/ frame, its calib.json's
  // T_cam_from_lidar replaced by the chain this test computes from the tables (Eigen's
  // quaternions, its own products): equal bit for bit. On the frame as it is, whose matrices
  // the tables' quaternions round-trip only to float precision: equal within 1e-4 m.
  const Table t(f.real_root / "v1.0-mini");
  const fs::path frame = out.path() / "frame";
  fs::copy(mvp::test::nuscenes_frame(), frame, fs::copy_options::recursive);
  // Ordered: the cameras' order in calib.json is the detections' and outputs' order.
  nlohmann::ordered_json calib = nlohmann::ordered_json::parse(slurp(frame / "calib.json"));
  const Json& lidar_sd = t.sample_data.at(r.token);
  for (auto& [name, cam] : calib["cameras"].items()) {
    const Json& cam_sd = t.sample_data.at(cam["sample_data_token"].get<std::string>());
    const Eigen::Isometry3d chain =
        t.global_from_sensor(cam_sd).inverse() * t.global_from_sensor(lidar_sd);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) cam["T_cam_from_lidar"][i][j] = chain.matrix()(i, j);
  }
  mvp::test::put(frame / "calib.json", calib.dump(1));
  for (const auto& [dir, tolerance] :
       {std::pair{frame, ""}, std::pair{mvp::test::nuscenes_frame(), " 1e-4"}}) {
    TempDir gen("dataset_real_generate");
    const auto g =
        mvp::test::run_tool({"generate", "--frame", dir.string(), "--out", gen.path().string(),
                             "--sweep", std::to_string(mvp::sweep_id(r.token))});
    INFO(g.output);
    REQUIRE(g.status == 0);
    CHECK(python("compare " + shell_quote((out.path() / r.output).string()) + " " +
                 shell_quote(gen.path().string()) + " 5" + tolerance) == 0);
  }
  TempDir gen("dataset_real_generate");
  REQUIRE(mvp::test::run_tool({"generate", "--frame", frame.string(), "--out", gen.path().string(),
                               "--sweep", std::to_string(mvp::sweep_id(r.token))})
              .status == 0);

  // The npy format: the set of `mvp generate`, and the README's verified in-image counts.
  TempDir npy("dataset_real_npy");
  o.out = npy.path();
  o.format = mvp::tools::OutputFormat::npy;
  REQUIRE(mvp::tools::run_dataset(o) == 0);
  const fs::path set = npy.path() /
                       "samples/LIDAR_TOP_VIRTUAL/"
                       "n015-2018-07-24-11-22-45+0800__LIDAR_TOP__1532402927647951.pcd.bin";
  for (const char* file :
       {"virtual_points.npy", "virtual_meta.npy", "painted_points.npy", "painted_index.npy"})
    CHECK_MESSAGE(slurp(set / file) == slurp(gen.path() / file), file);
  const Json summary = Json::parse(slurp(set / "summary.json"));
  const std::vector<int> readme = {3067, 3079, 3379, 4826, 4097, 3704};
  for (std::size_t c = 0; c < 6; ++c) CHECK(summary["cameras"][c]["in_image"] == readme[c]);
}

TEST_CASE("dataset kitti: the four frames of data/ equal mvp generate") {
  const Fixtures& f = fixtures();
  TempDir out("dataset_kitti");
  DatasetOptions o = sim_options(out.path());
  o.dataset = "kitti";
  o.root = f.kitti_root;
  o.detections = f.kitti_det;
  REQUIRE(mvp::tools::run_dataset(o) == 0);
  const auto m = manifest(out.path());
  REQUIRE(m.latest.size() == 4);
  for (const char* id : {"000000", "000001", "000002", "000008"}) {
    const auto& r = m.latest.at(id);
    CHECK(r.output == std::string("velodyne_virtual/") + id + ".bin.pkl.npy");
    TempDir gen("dataset_kitti_generate");
    const auto g =
        mvp::test::run_tool({"generate", "--frame", mvp::test::kitti_frame(id).string(), "--out",
                             gen.path().string(), "--sweep", std::to_string(mvp::sweep_id(id))});
    REQUIRE(g.status == 0);
    CHECK(python("compare " + shell_quote((out.path() / r.output).string()) + " " +
                 shell_quote(gen.path().string()) + " 4") == 0);
  }
}

TEST_CASE("dataset: the union of the shards is the full run, byte for byte (also via Slurm)") {
  TempDir out("dataset_shards");
  for (int i = 0; i < 3; ++i) {
    DatasetOptions o = sim_options(out.path());
    o.shard = {i, 3};
    o.jobs = 1;
    REQUIRE(mvp::tools::run_dataset(o) == 0);
  }
  require_same_tree(clean_run(), out.path());
  std::size_t total = 0;
  for (int i = 0; i < 3; ++i)
    total += manifest(out.path(), "shard-" + std::to_string(i) + "-of-3").latest.size();
  CHECK(total == fixtures().sim.lidar_sweeps);
  CHECK(mvp::tools::run_dataset_verify({out.path(), false}) == 0);

  // The Slurm array script, as its 4 tasks would run it.
  TempDir slurm("dataset_slurm");
  const std::string args = quoted_dataset_args(sim_args(slurm.path()));
  for (int i = 0; i < 4; ++i) {
    const std::string cmd =
        "MVP=" + shell_quote(mvp::test::tool_path()) + " SLURM_ARRAY_TASK_ID=" + std::to_string(i) +
        " SLURM_ARRAY_TASK_COUNT=4 SLURM_CPUS_PER_TASK=1 bash " +
        shell_quote(std::string(MVP_TESTS_DIR) + "/../tools/mvp/dataset/slurm_array.sh") + args +
        " > /dev/null 2>&1";
    REQUIRE(std::system(cmd.c_str()) == 0);
  }
  require_same_tree(clean_run(), slurm.path());
}

TEST_CASE("dataset: runs killed with SIGKILL and rerun end with the clean run's files") {
  TempDir dir("dataset_kill");
  // The CLI's wall time for a clean run, to aim the kills inside a run.
  const fs::path timing = dir / "timing";
  auto t0 = std::chrono::steady_clock::now();
  REQUIRE(wait_for(spawn_tool(sim_args(timing))) == 0);
  const double full_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::size_t n = fixtures().sim.lidar_sweeps;
  int mid_run_kills = 0;
  for (int attempt = 0; attempt < 8 && mid_run_kills < 2; ++attempt) {
    const fs::path out = dir / ("attempt" + std::to_string(attempt));
    std::vector<std::string> args = sim_args(out);
    args.insert(args.end(), {"--durability", attempt % 2 ? "file" : "batch"});
    const double at = full_s * (0.2 + 0.25 * (attempt % 3)) / (1 + attempt / 3);
    // Kill, kill the resume too, then let a third run finish.
    for (int kill = 0; kill < 2; ++kill) {
      const pid_t pid = spawn_tool(args);
      std::this_thread::sleep_for(std::chrono::duration<double>(at));
      ::kill(pid, SIGKILL);
      const int st = wait_for(pid);
      if (st == -SIGKILL && fs::exists(out / "manifest")) {
        std::size_t done = 0;
        for (const auto& [tok, r] : manifest(out).latest) done += r.done();
        if (done < n) ++mid_run_kills;
      }
    }
    REQUIRE(wait_for(spawn_tool(args)) == 0);
    require_same_tree(clean_run(), out);
    CHECK(mvp::tools::run_dataset_verify({out, false}) == 0);
  }
  CHECK_MESSAGE(mid_run_kills >= 2, "no kill landed inside a run (full run " << full_s << " s)");
}

TEST_CASE("dataset: a corrupt input fails only its sweep; fixed, a rerun completes") {
  const Fixtures& f = fixtures();
  TempDir dir("dataset_corrupt");
  const fs::path root = dir / "root";
  copy_tree(f.sim.root, root);
  const auto clean = manifest(clean_run());
  // Break: a lidar file (truncated), one image's detections (malformed JSON), another's RLE
  // size; and remove a third image's detections (not an error: no detections, counted).
  const fs::path det = root / "detections";
  std::vector<const mvp::tools::ManifestRecord*> records;
  for (const auto& [tok, r] : clean.latest) records.push_back(&r);
  const std::string bad_lidar = records[0]->lidar;
  fs::resize_file(root / bad_lidar, fs::file_size(root / bad_lidar) - 3);
  // The first image of a channel, from the n-th sweep on, that has detections.
  const auto image_with_detections = [&](std::size_t from, const char* channel) {
    for (std::size_t k = from; k < records.size(); ++k) {
      const std::string img = records[k]->images[channel];
      if (!Json::parse(slurp(det / (img + ".json"))).empty()) return img;
    }
    FAIL("no image with detections");
    return std::string();
  };
  const std::string bad_json = image_with_detections(7, "CAM_BACK");
  const std::string bad_size = image_with_detections(14, "CAM_FRONT_LEFT");
  const std::string no_dets = image_with_detections(21, "CAM_FRONT");
  mvp::test::put(det / (bad_json + ".json"), "[{\"score\": 0.5,");
  Json list = Json::parse(slurp(det / (bad_size + ".json")));
  list[0]["segmentation"]["size"] = {100, 200};
  mvp::test::put(det / (bad_size + ".json"), list.dump());
  fs::remove(det / (no_dets + ".json"));
  // Sweeps that use a broken file.
  std::set<std::string> expect_failed, expect_missing;
  for (const auto& [tok, r] : clean.latest) {
    bool uses = r.lidar == bad_lidar, uses_missing = false;
    for (const auto& [ch, img] : r.images.items()) {
      uses |= img == bad_json || img == bad_size;
      uses_missing |= img == no_dets;
    }
    if (uses) expect_failed.insert(tok);
    if (uses_missing && !uses) expect_missing.insert(tok);
  }
  REQUIRE(expect_failed.size() >= 3);

  TempDir out("dataset_corrupt_out");
  DatasetOptions o = sim_options(out.path());
  o.root = root;
  o.detections = det;
  CHECK(mvp::tools::run_dataset(o) == 1);
  const auto m = manifest(out.path());
  std::set<std::string> failed;
  for (const auto& [tok, r] : m.latest) {
    if (r.status == "failed") {
      failed.insert(tok);
      CHECK(!fs::exists(out.path() / r.output));
      const bool names_file = r.error.find(bad_lidar) != std::string::npos ||
                              r.error.find(bad_json) != std::string::npos ||
                              r.error.find(bad_size) != std::string::npos;
      CHECK_MESSAGE(names_file, r.error);
    } else {
      if (expect_missing.count(tok))
        CHECK(r.counts["detection_files_missing"] == 1);  // fewer detections: other points
      else
        CHECK(slurp(out.path() / r.output) == slurp(clean_run() / r.output));
    }
  }
  CHECK(failed == expect_failed);
  CHECK(m.latest.at(*expect_missing.begin()).status == "ok");
  CHECK(mvp::tools::run_dataset_verify({out.path(), false}) == 1);

  // Repaired, the rerun redoes only the failed sweeps.
  fs::copy_file(f.sim.root / bad_lidar, root / bad_lidar, fs::copy_options::overwrite_existing);
  fs::copy_file(f.sim.detections / (bad_json + ".json"), det / (bad_json + ".json"),
                fs::copy_options::overwrite_existing);
  fs::copy_file(f.sim.detections / (bad_size + ".json"), det / (bad_size + ".json"),
                fs::copy_options::overwrite_existing);
  CHECK(mvp::tools::run_dataset(o) == 0);
  std::size_t skipped = 0, redone = 0;
  for (const auto& [tok, r] : manifest(out.path()).latest) {
    skipped += r.status == "skipped";
    redone += r.status == "ok";
    CHECK(r.done());
  }
  CHECK(redone == expect_failed.size());
  CHECK(skipped == f.sim.lidar_sweeps - expect_failed.size());
}

TEST_CASE("dataset verify: missing, damaged and unrun outputs are listed") {
  TempDir dir("dataset_verify");
  const fs::path out = dir / "out";
  copy_tree(clean_run(), out);
  CHECK(mvp::tools::run_dataset_verify({out, false}) == 0);
  const auto m = manifest(out);
  auto it = m.latest.begin();
  fs::remove(out / it->second.output);
  ++it;
  fs::resize_file(out / it->second.output, fs::file_size(out / it->second.output) - 1);
  ++it;
  // Same size, damaged content: only the full check sees it.
  std::string bytes = slurp(out / it->second.output);
  bytes[bytes.size() - 1] = 'x';  // the pickle's STOP
  mvp::test::put(out / it->second.output, bytes);
  const auto v = mvp::test::run_tool({"dataset", "verify", "--out", out.string()});
  CHECK(v.status == 1);
  CHECK(v.output.find("3 problems") != std::string::npos);
  CHECK(v.output.find("missing") != std::string::npos);
  CHECK(v.output.find("bytes, the manifest records") != std::string::npos);
  CHECK(v.output.find("unsupported pickle opcode 0x78") != std::string::npos);
  const auto q = mvp::test::run_tool({"dataset", "verify", "--out", out.string(), "--quick"});
  CHECK(q.status == 1);
  CHECK(q.output.find("2 problems") != std::string::npos);
  // A shard of a 2-shard run that never started.
  TempDir half("dataset_verify_half");
  DatasetOptions o = sim_options(half.path());
  o.shard = {1, 2};
  REQUIRE(mvp::tools::run_dataset(o) == 0);
  const auto h = mvp::test::run_tool({"dataset", "verify", "--out", half.path().string()});
  CHECK(h.status == 1);
  CHECK(h.output.find("shard 0/2 has never started") != std::string::npos);
}

TEST_CASE("dataset: resuming with other options, a concurrent run and bad options are refused") {
  TempDir dir("dataset_refuse");
  const fs::path out = dir / "out";
  DatasetOptions o = sim_options(out);
  o.scenes = {"scene-1000"};
  REQUIRE(mvp::tools::run_dataset(o) == 0);
  o.pipeline.seed = 7;
  CHECK(mvp::test::error_message([&] {
          (void)mvp::tools::run_dataset(o);
        }).find("holds outputs of a run with other options (seed: 0 != 7)") != std::string::npos);
  o.pipeline.seed = 0;
  {
    const mvp::tools::ManifestWriter holder(out / "manifest" / "shard-0-of-1.jsonl");
    CHECK(mvp::test::error_message([&] {
            (void)mvp::tools::run_dataset(o);
          }).find("another `mvp dataset` run of this shard") != std::string::npos);
  }
  CHECK(mvp::tools::run_dataset(o) == 0);  // the lock is released
  const auto bad = [&](std::vector<std::string> args) { return mvp::test::run_tool(args); };
  CHECK(bad({"dataset", "nuscenes", "--root", "x", "--detections", "y", "--out", "z", "--shard",
             "3/3"})
            .output.find("--shard: '3/3'") != std::string::npos);
  CHECK(bad({"dataset", "waymo"}).output.find("unknown dataset 'waymo'") != std::string::npos);
  CHECK(bad({"dataset", "nuscenes", "--root", "/nonexistent", "--detections", dir.path().string(),
             "--out", (dir / "o1").string()})
            .output.find("--root: '/nonexistent' is not a directory") != std::string::npos);
  CHECK(bad({"dataset", "kitti", "--root", "/nonexistent", "--detections", "y", "--out", "z"})
            .output.find("--detections: 'y' is not a directory") != std::string::npos);
  CHECK(bad({"dataset", "nuscenes", "--root", fixtures().sim.root.string(), "--version",
             fixtures().sim.version, "--detections", fixtures().sim.detections.string(), "--out",
             (dir / "o2").string(), "--scenes", "scene-9"})
            .output.find("no scene named 'scene-9'") != std::string::npos);
  // A dry run plans and writes nothing.
  const auto dry = bad({"dataset", "nuscenes", "--root", fixtures().sim.root.string(), "--version",
                        fixtures().sim.version, "--detections", "nowhere", "--out",
                        (dir / "dry").string(), "--dry-run"});
  CHECK(dry.status == 0);
  CHECK(dry.output.find("\"sweeps\": " + std::to_string(fixtures().sim.lidar_sweeps)) !=
        std::string::npos);
  CHECK(!fs::exists(dir / "dry"));
}

TEST_CASE("dataset: a Dask LocalCluster with 2 workers gives the single-process files") {
  REQUIRE_MESSAGE(std::system("/usr/bin/python3 -c 'import distributed' >/dev/null 2>&1") == 0,
                  "the Dask driver needs /usr/bin/python3 with distributed (apt-get install "
                  "python3-distributed)");
  TempDir out("dataset_dask");
  const auto a = sim_args(out.path());
  std::string cmd = "/usr/bin/python3 " +
                    shell_quote(std::string(MVP_TESTS_DIR) + "/../tools/mvp/dataset/mvp_dask.py") +
                    " --local-workers 2 --shards 4 --verify --mvp " +
                    shell_quote(mvp::test::tool_path()) + " --";
  cmd += quoted_dataset_args(a);
  const auto r = mvp::test::run_command(cmd);
  const std::string& output = r.output;
  INFO(output);
  CHECK(r.status == 0);
  CHECK(output.find("cluster: 2 workers") != std::string::npos);
  for (int i = 0; i < 4; ++i)
    CHECK(output.find("shard " + std::to_string(i) + "/4") != std::string::npos);
  require_same_tree(clean_run(), out.path());
}
