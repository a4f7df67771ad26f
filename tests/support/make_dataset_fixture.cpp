// mvp_dataset_fixture: writes the datasets of support/dataset_fixture.hpp, for the benchmark
// (bench/dataset/run.sh) and for trying `mvp dataset` by hand.
//
//   mvp_dataset_fixture nuscenes-sim OUT [--scenes N] [--samples N] [--width W] [--height H]
//                                        [--objects N] [--columns N] [--seed S]
//                                        [--speed M_PER_S] [--yaw-rate RAD_PER_S]
//   mvp_dataset_fixture nuscenes-real OUT FRAME_DIR     (data/nuscenes/<token>)
//   mvp_dataset_fixture kitti OUT DATA_KITTI_DIR        (data/kitti)
//
// nuscenes-sim writes OUT/v1.0-sim, OUT/samples, OUT/sweeps and OUT/detections; nuscenes-real
// OUT/v1.0-mini, OUT/samples and OUT/detections; kitti OUT/training and OUT/detections.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "support/dataset_fixture.hpp"

namespace {

int usage() {
  std::fputs(
      "usage: mvp_dataset_fixture nuscenes-sim OUT [--scenes N] [--samples N] [--width W]\n"
      "                           [--height H] [--objects N] [--columns N] [--seed S]\n"
      "                           [--speed M_PER_S] [--yaw-rate RAD_PER_S]\n"
      "       mvp_dataset_fixture nuscenes-real OUT FRAME_DIR\n"
      "       mvp_dataset_fixture kitti OUT DATA_KITTI_DIR\n",
      stderr);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return usage();
  const std::string what = argv[1];
  const std::filesystem::path out = argv[2];
  const auto t0 = std::chrono::steady_clock::now();
  try {
    if (what == "nuscenes-sim") {
      mvp::test::SimNuScenesConfig cfg;
      for (int i = 3; i + 1 < argc; i += 2) {
        const std::string key = argv[i];
        const long long v = std::atoll(argv[i + 1]);
        if (key == "--scenes")
          cfg.scenes = int(v);
        else if (key == "--samples")
          cfg.samples_per_scene = int(v);
        else if (key == "--width")
          cfg.image_size.width = int(v);
        else if (key == "--height")
          cfg.image_size.height = int(v);
        else if (key == "--objects")
          cfg.objects = int(v);
        else if (key == "--columns")
          cfg.lidar_columns = int(v);
        else if (key == "--seed")
          cfg.seed = static_cast<std::uint64_t>(v);
        else if (key == "--speed")
          cfg.speed = std::atof(argv[i + 1]);
        else if (key == "--yaw-rate")
          cfg.yaw_rate = std::atof(argv[i + 1]);
        else
          return usage();
      }
      const auto f = mvp::test::make_sim_nuscenes(out, cfg);
      std::printf("%s: %zu lidar sweeps (%zu key frames), %zu images, %zu detections in %.1f s\n",
                  out.string().c_str(), f.lidar_sweeps, f.key_frames, f.images,
                  f.detections_written,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    } else if (what == "nuscenes-real" && argc == 4) {
      mvp::test::make_real_nuscenes(out, argv[3], out / "detections");
    } else if (what == "kitti" && argc == 4) {
      mvp::test::make_kitti(out / "training", argv[3], out / "detections");
    } else {
      return usage();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mvp_dataset_fixture: %s\n", e.what());
    return 1;
  }
  return 0;
}
