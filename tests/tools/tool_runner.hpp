// Runs build/bin/ace-tool (or another of our binaries) through the shell, as a user would,
// capturing its output.
#pragma once

#include <sys/wait.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "source_tree.hpp"

namespace ace::test {

struct ToolResult {
  int status = -1;
  std::string out;
  std::string err;
};

inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

inline std::filesystem::path TestDir() {
  const auto dir =
      std::filesystem::temp_directory_path() / ("ace_tools_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

// Runs build/bin/<binary> with `args` appended to the command line as is (quote where needed);
// `input` goes to stdin, `env` ("NAME=value ...") into its environment.
inline ToolResult RunBinary(const std::string& binary, const std::string& args,
                            const std::string& input = "", const std::string& env = "") {
  const auto dir = TestDir();
  std::ofstream(dir / "stdin") << input;
  const std::string command = (env.empty() ? "" : "env " + env + " ") +
                              std::string(ACE_BINARY_DIR) + "/bin/" + binary + " " + args + " < " +
                              (dir / "stdin").string() + " > " + (dir / "stdout").string() +
                              " 2> " + (dir / "stderr").string();
  const int raw = std::system(command.c_str());
  ToolResult result;
  result.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  result.out = ReadText(dir / "stdout");
  result.err = ReadText(dir / "stderr");
  return result;
}

inline ToolResult RunTool(const std::string& args, const std::string& input = "") {
  return RunBinary("ace-tool", args, input);
}

// `--set` arguments for the configuration's data paths: the tool resolves them against the
// working directory, and tests run elsewhere.
inline std::string Datasets() {
  std::string args;
  for (const std::string& assignment : SourceTreeDataPaths())
    args += "--set " + assignment + " ";
  return args;
}

}  // namespace ace::test
