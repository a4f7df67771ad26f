// mvp: multimodal virtual points from the command line. See `mvp --help`.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "cli/commands.hpp"
#include "mvp/core/error.hpp"
#include "mvp/version.hpp"

namespace {

std::string usage_text() {
  std::string s =
      "usage: mvp <command> [options]\n"
      "\n"
      "Multimodal virtual points (Yin, Zhou, Kraehenbuehl, NeurIPS 2021): lift 2D instance masks\n"
      "into semantically labelled 3D points next to the lidar points of far and small objects.\n"
      "\n"
      "commands:\n";
  for (const mvp::tools::Command& c : mvp::tools::commands()) {
    std::string line = "  " + std::string(c.name);
    line.resize(15, ' ');
    s += line + std::string(c.summary) + "\n";
  }
  s += "\n`mvp <command> --help` lists a command's options; `mvp --version` prints the version.\n";
  return s;
}

std::string command_names() {
  std::string s;
  for (const mvp::tools::Command& c : mvp::tools::commands())
    s += (s.empty() ? "" : ", ") + std::string(c.name);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::fputs(usage_text().c_str(), argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string command = argv[1];
  if (command == "--version") {
    std::printf("mvp %s\n", mvp::version_string);
    return 0;
  }
  try {
    for (const mvp::tools::Command& c : mvp::tools::commands())
      if (c.name == command) return c.run(argc, argv);
    std::fprintf(stderr, "mvp: unknown command '%s' (%s; see mvp --help)\n", command.c_str(),
                 command_names().c_str());
    return 2;
  } catch (const mvp::Error& e) {
    std::fprintf(stderr, "mvp %s: %s\n", command.c_str(), e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mvp %s: unexpected error: %s\n", command.c_str(), e.what());
    return 1;
  }
}
