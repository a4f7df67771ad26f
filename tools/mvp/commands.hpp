#pragma once
// The subcommands of the mvp tool. Each returns the process exit code; errors are thrown as
// mvp::Error and reported by main() as one line.
namespace mvp::tools {

int cmd_generate(int argc, char** argv);
int cmd_demo(int argc, char** argv);
int cmd_eval_depth(int argc, char** argv);

}  // namespace mvp::tools
