// mvp: multimodal virtual points from the command line. See `mvp --help`.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "commands.hpp"
#include "mvp/core/error.hpp"
#include "mvp/version.hpp"

namespace {

constexpr const char* kUsage =
    "usage: mvp <command> [options]\n"
    "\n"
    "Multimodal virtual points (Yin, Zhou, Kraehenbuehl, NeurIPS 2021): lift 2D instance masks\n"
    "into semantically labelled 3D points next to the lidar points of far and small objects.\n"
    "\n"
    "commands:\n"
    "  generate     virtual and painted points for one frame directory\n"
    "  demo         the same on a built-in synthetic scene (no data needed), with pictures\n"
    "  eval-depth   depth-completion accuracy (the paper's hidden-points protocol)\n"
    "\n"
    "`mvp <command> --help` lists a command's options; `mvp --version` prints the version.\n";

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string command = argv[1];
  if (command == "--version") {
    std::printf("mvp %s\n", mvp::version_string);
    return 0;
  }
  try {
    if (command == "generate") return mvp::tools::cmd_generate(argc, argv);
    if (command == "demo") return mvp::tools::cmd_demo(argc, argv);
    if (command == "eval-depth") return mvp::tools::cmd_eval_depth(argc, argv);
    std::fprintf(stderr, "mvp: unknown command '%s' (generate, demo, eval-depth; see mvp --help)\n",
                 command.c_str());
    return 2;
  } catch (const mvp::Error& e) {
    std::fprintf(stderr, "mvp %s: %s\n", command.c_str(), e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mvp %s: unexpected error: %s\n", command.c_str(), e.what());
    return 1;
  }
}
