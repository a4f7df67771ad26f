// `mvp dataset nuscenes|kitti|verify`: the argv front-end of dataset/dataset.hpp.
#include <cstdio>
#include <cstring>

#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/pipeline_args.hpp"
#include "dataset/dataset.hpp"
#include "mvp/core/error.hpp"

namespace mvp::tools {
namespace {

std::vector<OptionSpec> run_options(bool nuscenes) {
  std::vector<OptionSpec> specs = {
      {"root", "DIR",
       nuscenes ? "the nuScenes root: VERSION/ tables, samples/, sweeps/ (required)"
                : "KITTI's training/ (or testing/): velodyne/, calib/, image_2/ (required)"},
      {"detections", "DIR",
       nuscenes ? "detections mirroring the image tree: DIR/samples/CAM_FRONT/X.jpg.json "
                  "(required; docs/DATASET.md)"
                : "detections mirroring image_2/: DIR/image_2/<id>.png.json (required)"},
      {"out", "DIR", "output directory, created if missing (required)"}};
  if (nuscenes) {
    specs.push_back(
        {"version", "NAME", "the tables' directory under --root (default v1.0-trainval)"});
    specs.push_back({"sweeps", "N",
                     "per key frame, the key frame and up to N - 1 earlier lidar sweeps (default "
                     "10)"});
    specs.push_back({"scenes", "LIST", "comma-separated scene names (default: all)"});
  }
  const std::vector<OptionSpec> common = {
      {"shard", "I/N",
       "process shard I of N (0 <= I < N) of the token-sorted sweeps; Slurm: "
       "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT"},
      {"jobs", "J", "worker threads (default: the core count)"},
      {"format", "pkl|npy",
       "pkl: the reference's *.pkl.npy dict files (default); npy: the .npy set of mvp generate "
       "per sweep"},
      {"durability", "batch|file|none",
       "batch: one syncfs per batch before the manifest records it (default); file: fsync every "
       "file; none: no syncs"},
      {"min-score", "X", "drop detections scoring below X (default 0)"},
      {"dry-run", "", "read the tables and plan, report, write nothing"},
      {"progress-interval", "S",
       "without a terminal, a progress line every S seconds (default 5; 0: none)"},
  };
  specs.insert(specs.end(), common.begin(), common.end());
  const std::vector<OptionSpec> pipeline = pipeline_option_specs();
  specs.insert(specs.end(), pipeline.begin(), pipeline.end());
  return specs;
}

const std::vector<OptionSpec>& verify_options() {
  static const std::vector<OptionSpec> specs = {
      {"out", "DIR", "the output directory of mvp dataset runs (required)"},
      {"quick", "", "compare sizes with the manifest only, without loading each file"}};
  return specs;
}

int dataset_usage(std::FILE* to) {
  std::fputs(
      "usage: mvp dataset nuscenes|kitti|verify [options]\n"
      "\n"
      "Virtual points for a whole dataset as it lies on disk, written as the reference's\n"
      "*.pkl.npy files that CenterPoint and BEVFusion load; sharded, resumable, threaded.\n"
      "\n"
      "  mvp dataset nuscenes --root ROOT --detections DET --out OUT [--sweeps 10] ...\n"
      "  mvp dataset kitti --root ROOT/training --detections DET --out OUT ...\n"
      "  mvp dataset verify --out OUT\n"
      "\n"
      "`mvp dataset nuscenes --help` lists the options; docs/DATASET.md has the details.\n",
      to);
  return to == stdout ? 0 : 2;
}

int run(const std::string& which, int argc, char** argv) {
  const bool nuscenes = which == "nuscenes";
  const std::vector<OptionSpec> specs = run_options(nuscenes);
  const Args args(argc, argv, 3, specs);
  if (args.help()) {
    std::fputs(usage("dataset " + which,
                     nuscenes ? "Virtual points for every lidar sweep of a nuScenes version "
                                "(key frames and their earlier sweeps)."
                              : "Virtual points for every velodyne scan of a KITTI split.",
                     specs)
                   .c_str(),
               stdout);
    return 0;
  }
  DatasetOptions o;
  o.dataset = which;
  o.root = args.required("root");
  o.detections = args.required("detections");
  o.out = args.required("out");
  if (nuscenes) {
    o.version = args.get_or("version", o.version);
    o.sweeps = int(args.integer_or("sweeps", 10, 1, 1000));
    if (const auto s = args.get("scenes")) {
      o.scenes = split_list(*s);
      if (o.scenes.empty()) detail::fail("--scenes: no scene names in '", *s, "'");
    }
  }
  if (const auto s = args.get("shard")) o.shard = ShardSpec::parse(*s);
  o.jobs = int(args.integer_or("jobs", 0, 1, 1024));
  const std::string format = args.get_or("format", "pkl");
  if (format == "pkl")
    o.format = OutputFormat::pkl;
  else if (format == "npy")
    o.format = OutputFormat::npy;
  else
    detail::fail("--format: '", format, "' (pkl or npy)");
  const std::string durability = args.get_or("durability", "batch");
  if (durability == "batch")
    o.durability = Durability::batch;
  else if (durability == "file")
    o.durability = Durability::file;
  else if (durability == "none")
    o.durability = Durability::none;
  else
    detail::fail("--durability: '", durability, "' (batch, file or none)");
  o.pipeline = pipeline_options(args);  // a sweep's stream id comes from its token
  o.classes = class_list(args);
  o.min_score = args.number_or("min-score", 0);
  o.dry_run = args.flag("dry-run");
  o.progress_interval_s = args.number_or("progress-interval", 5);
  if (!(o.progress_interval_s >= 0))
    detail::fail("--progress-interval: ", o.progress_interval_s, " (must be >= 0)");
  return run_dataset(o);
}

}  // namespace

int cli_dataset(int argc, char** argv) {
  if (argc < 3) return dataset_usage(stderr);
  const std::string which = argv[2];
  if (which == "--help" || which == "-h") return dataset_usage(stdout);
  if (which == "nuscenes" || which == "kitti") return run(which, argc, argv);
  if (which == "verify") {
    const Args args(argc, argv, 3, verify_options());
    if (args.help()) {
      std::fputs(usage("dataset verify",
                       "Checks that every planned output of the runs into --out exists, matches "
                       "its manifest record and loads; lists what is missing or failed.",
                       verify_options())
                     .c_str(),
                 stdout);
      return 0;
    }
    return run_dataset_verify({args.required("out"), args.flag("quick")});
  }
  detail::fail("dataset: unknown dataset '", which, "' (nuscenes, kitti or verify)");
}

}  // namespace mvp::tools
