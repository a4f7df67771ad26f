#pragma once
// Runs the mvp executable (path in $MVP_TOOL, set by CTest) and captures its exit status and
// output. A test that needs the tool and cannot find it fails.
#include <doctest/doctest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace mvp::test {

struct ToolRun {
  int status = -1;     // exit code
  std::string output;  // stdout and stderr together
};

inline std::string tool_path() {
  const char* p = std::getenv("MVP_TOOL");
  if (!p || !std::filesystem::exists(p))
    FAIL("the mvp tool was not found: set MVP_TOOL to its path (CTest does)");
  return p;
}

inline std::string shell_quote(const std::string& s) {
  std::string q(1, '\'');
  for (char c : s) {
    if (c == '\'')
      q.append("'\\''");
    else
      q.push_back(c);
  }
  q.push_back('\'');
  return q;
}

// Runs a shell command line, capturing stdout and stderr together.
inline ToolRun run_command(std::string cmd) {
  cmd.append(" 2>&1");
  ToolRun r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  REQUIRE(pipe);
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int st = ::pclose(pipe);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline ToolRun run_tool(const std::vector<std::string>& args) {
  std::string cmd = shell_quote(tool_path());
  for (const auto& a : args) cmd.append(" ").append(shell_quote(a));
  return run_command(cmd);
}

}  // namespace mvp::test
