// The hostile-input corpus (tests/hostile/, described by expected.tsv): every
// file gets a one-line error naming the file (and line and column where they
// apply) and the problem, a non-zero exit and no output file; CRLF line ends
// and a byte-order mark are accepted.
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

struct Expectation {
  std::string file, command, text;
  int exit_code = 0;
};

std::vector<Expectation> Manifest() {
  std::vector<Expectation> cases;
  std::ifstream in(std::string(CRADLE_HOSTILE_DIR) + "/expected.tsv");
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    Expectation e;
    std::string code;
    std::getline(fields, e.file, '\t');
    std::getline(fields, e.command, '\t');
    std::getline(fields, code, '\t');
    std::getline(fields, e.text);
    e.exit_code = std::stoi(code);
    cases.push_back(e);
  }
  return cases;
}

// Exit code, with stderr (only) in *error_output.
int RunTool(const std::string& args, std::string* error_output) {
  const std::string command = std::string(CRADLE_TOOL_PATH) + " " + args + " 2>&1 >/dev/null";
  FILE* pipe = ::popen(command.c_str(), "r");
  std::array<char, 4096> buffer;
  error_output->clear();
  while (std::fgets(buffer.data(), static_cast<int>(buffer.size()), pipe) != nullptr) {
    *error_output += buffer.data();
  }
  const int status = ::pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(HostileInput, EachFileGetsItsOneLineError) {
  const std::vector<Expectation> cases = Manifest();
  ASSERT_GE(cases.size(), 25u);
  const std::string dir = testing::ScratchDir();
  const std::string hostile = std::string(CRADLE_HOSTILE_DIR) + "/";
  for (const Expectation& e : cases) {
    std::string args;
    std::vector<std::string> outputs;
    if (e.command == "estimate") {
      args = "estimate --model " + testing::DataPath("sample.yaml") + " --log " + hostile + e.file +
             " --out " + dir + "/e.csv --mode direct";
      outputs = {dir + "/e.csv"};
    } else if (e.command == "model") {
      args = "estimate --model " + hostile + e.file + " --log " +
             testing::DataPath("sample_log.csv") + " --out " + dir + "/e.csv";
      outputs = {dir + "/e.csv"};
    } else {
      args = "simulate --scenario " + hostile + e.file + " --truth " + dir + "/t.csv --log " + dir +
             "/l.csv";
      outputs = {dir + "/t.csv", dir + "/l.csv"};
    }
    std::string error_output;
    EXPECT_EQ(RunTool(args, &error_output), e.exit_code) << e.file << ": " << error_output;
    for (const std::string& output : outputs) {
      EXPECT_EQ(testing::FileExists(output), e.exit_code == 0) << e.file << " / " << output;
      std::remove(output.c_str());
    }
    if (e.exit_code == 0) continue;
    // One line, "cradle: error: <file>...: <problem>".
    EXPECT_EQ(std::count(error_output.begin(), error_output.end(), '\n'), 1) << error_output;
    EXPECT_EQ(error_output.rfind("cradle: error: ", 0), 0u) << error_output;
    EXPECT_NE(error_output.find(e.file), std::string::npos) << error_output;
    EXPECT_NE(error_output.find(e.text), std::string::npos)
        << e.file << ": expected '" << e.text << "' in: " << error_output;
    EXPECT_LT(error_output.size(), 400u) << e.file << ": the error line is too long";
  }
}

}  // namespace
}  // namespace cradle
