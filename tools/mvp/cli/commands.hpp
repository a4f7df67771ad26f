#pragma once
// The command table of the mvp tool (after COLMAP's exe/colmap.cc): each command is a name, a
// one-line summary and a thin argv front-end that parses its options into the typed options of
// its app/ entry point. main() dispatches through this table and prints it as the command list.
// A front-end returns the exit code; errors are thrown as mvp::Error and reported by main().
#include <span>
#include <string_view>

namespace mvp::tools {

int cli_generate(int argc, char** argv);
int cli_demo(int argc, char** argv);
int cli_eval_depth(int argc, char** argv);
int cli_dataset(int argc, char** argv);

struct Command {
  std::string_view name;
  std::string_view summary;
  int (*run)(int argc, char** argv);  // argv[1] is the command name
};

inline std::span<const Command> commands() {
  static constexpr Command table[] = {
      {"generate", "virtual and painted points for one frame directory", cli_generate},
      {"demo", "the same on a built-in synthetic scene (no data needed), with pictures", cli_demo},
      {"eval-depth", "depth-completion accuracy (the paper's hidden-points protocol)",
       cli_eval_depth},
      {"dataset", "a whole nuScenes or KITTI dataset: sharded, resumable, the reference's files",
       cli_dataset},
  };
  return table;
}

}  // namespace mvp::tools
