// Live streaming: a log read row by row gives what the whole file gives, and
// `cradle estimate --mode online --log - --out -` writes each row's estimate
// before the next row of its input has arrived.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cradle/log_estimator.h"
#include "cradle/scenario.h"
#include "cradle/simulator.h"
#include "cradle/tactile_log.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

// Every log of the hostile corpus, read whole and read as a stream: the same
// samples, or the same error.
TEST(TactileLogStream, ReadsWhatTheWholeFileReads) {
  int files = 0;
  for (const char* name :
       {"log_binary.csv", "log_crlf_bom.csv", "log_degrees.csv", "log_duplicate_time.csv",
        "log_duplicated_column.csv", "log_empty.csv", "log_header_only.csv", "log_inf.csv",
        "log_missing_column.csv", "log_non_numeric.csv", "log_time_backwards.csv",
        "log_truncated.csv", "log_very_long_line.csv"}) {
    const std::string path = std::string(CRADLE_HOSTILE_DIR) + "/" + name;
    TactileLog whole;
    std::string whole_error;
    const bool whole_ok = ReadTactileLog(path, &whole, &whole_error);
    std::ifstream in(path, std::ios::binary);
    ASSERT_TRUE(in) << path;
    TactileLogStream stream(&in, path);
    std::vector<TactileSample> streamed;
    std::string stream_error;
    bool stream_ok = true;
    while (true) {
      TactileSample sample;
      bool end = false;
      if (!stream.Next(&sample, &end, &stream_error)) {
        stream_ok = false;
        break;
      }
      if (end) break;
      streamed.push_back(sample);
    }
    EXPECT_EQ(stream_ok, whole_ok) << name;
    if (whole_ok && stream_ok) {
      ASSERT_EQ(streamed.size(), whole.samples.size()) << name;
      for (std::size_t k = 0; k < streamed.size(); ++k) EXPECT_EQ(streamed[k].t, whole.samples[k].t);
    } else {
      EXPECT_EQ(stream_error, whole_error) << name;
    }
    ++files;
  }
  EXPECT_EQ(files, 13);
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Reads from `fd` until `lines` complete lines have arrived or `timeout_s`
// has passed; returns what was read.
std::string ReadLines(int fd, int lines, double timeout_s) {
  std::string text;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<int>(timeout_s * 1000));
  while (std::count(text.begin(), text.end(), '\n') < lines) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) break;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left)) <= 0) break;
    char buffer[4096];
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n <= 0) break;
    text.append(buffer, static_cast<std::size_t>(n));
  }
  return text;
}

TEST(Streaming, OnlineRowsLeaveBeforeTheInputEnds) {
  const std::string model = testing::DataPath("sample_async.yaml");
  const std::string log_path = testing::DataPath("sample_async_log.csv");
  const std::string log = ReadAll(log_path);
  // Header, then the first 40 rows.
  std::size_t cut = 0;
  for (int lines = 0; lines < 41; ++lines) cut = log.find('\n', cut) + 1;
  int to_child[2], from_child[2];
  ASSERT_EQ(::pipe(to_child), 0);
  ASSERT_EQ(::pipe(from_child), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::dup2(to_child[0], 0);
    ::dup2(from_child[1], 1);
    ::close(to_child[1]);
    ::close(from_child[0]);
    ::execl(CRADLE_TOOL_PATH, "cradle", "estimate", "--model", model.c_str(), "--log", "-",
            "--out", "-", "--mode", "online", "--quiet", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(to_child[0]);
  ::close(from_child[1]);
  ASSERT_EQ(::write(to_child[1], log.data(), cut), static_cast<ssize_t>(cut));
  // The input is still open: the header and 40 estimated rows must come out.
  std::string out = ReadLines(from_child[0], 41, 30.0);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 41) << "rows did not stream";
  const std::string rest = log.substr(cut);
  ASSERT_EQ(::write(to_child[1], rest.data(), rest.size()), static_cast<ssize_t>(rest.size()));
  ::close(to_child[1]);
  out += ReadLines(from_child[0], 1 << 30, 60.0);
  ::close(from_child[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  // Byte for byte what the file-to-file run writes.
  const std::string file_out = testing::ScratchDir() + "/online.csv";
  const std::string command = std::string(CRADLE_TOOL_PATH) + " estimate --model " + model +
                              " --log " + log_path + " --out " + file_out +
                              " --mode online --quiet";
  ASSERT_EQ(std::system(command.c_str()), 0);
  EXPECT_EQ(out, ReadAll(file_out));
}

TEST(Streaming, EveryModeReadsStandardInput) {
  const std::string model = testing::DataPath("sample.yaml");
  const std::string log = testing::DataPath("sample_log.csv");
  const std::string dir = testing::ScratchDir();
  for (const char* mode : {"batch", "fixed-lag", "direct", "online"}) {
    const std::string a = dir + "/" + mode + "_file.csv", b = dir + "/" + mode + "_pipe.csv";
    const std::string base = std::string(CRADLE_TOOL_PATH) + " estimate --quiet --model " +
                             model + " --mode " + mode;
    ASSERT_EQ(std::system((base + " --log " + log + " --out " + a).c_str()), 0) << mode;
    ASSERT_EQ(std::system((base + " --log - --out - < " + log + " > " + b).c_str()), 0) << mode;
    EXPECT_EQ(ReadAll(a), ReadAll(b)) << mode;
  }
}

// The bundled sample's scenario for 100 s (10 001 rows), written to `path`.
void WriteLongLog(const std::string& path) {
  Scenario scenario;
  std::string error;
  ASSERT_TRUE(LoadScenario(testing::DataPath("sample.yaml"), &scenario, &error)) << error;
  scenario.duration = 100.0;
  SimulationResult sim;
  ASSERT_TRUE(Simulate(scenario, 3, &sim, &error)) << error;
  ASSERT_TRUE(WriteTactileLog(path, sim.log, &error)) << error;
}

// An online estimate of 10 001 rows (about 6 MB, written to the output's
// temporary file a megabyte at a time) is byte for byte the one streamed to
// stdout.
TEST(Streaming, ALongOnlineFileIsTheStreamedRows) {
  const std::string dir = testing::ScratchDir();
  const std::string log = dir + "/long.csv";
  ASSERT_NO_FATAL_FAILURE(WriteLongLog(log));
  const std::string base = std::string(CRADLE_TOOL_PATH) + " estimate --quiet --model " +
                           testing::DataPath("sample.yaml") + " --mode online --log " + log;
  ASSERT_EQ(std::system((base + " --out " + dir + "/file.csv").c_str()), 0);
  ASSERT_EQ(std::system((base + " --out - > " + dir + "/stdout.csv").c_str()), 0);
  const std::string file = ReadAll(dir + "/file.csv");
  EXPECT_GT(file.size(), std::size_t{3} << 20) << "several of the writer's pieces";
  EXPECT_TRUE(file == ReadAll(dir + "/stdout.csv"));
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    EXPECT_NE(entry.path().filename().string()[0], '.') << "a temporary file left behind";
  }
}

// A write that fails mid-run (the file-size limit: EFBIG) fails the run with
// the output's name, leaves no output and removes the temporary file.
TEST(Streaming, AWriteThatFailsMidRunNamesTheOutputAndLeavesNothing) {
  const std::string dir = testing::ScratchDir();
  const std::string log = dir + "/long.csv", out = dir + "/out.csv";
  ASSERT_NO_FATAL_FAILURE(WriteLongLog(log));
  // Files of at most 2048 blocks of 1 kB for the tool (it only reads the
  // log), less than its estimate. SIGXFSZ ignored (inherited through exec),
  // so the write returns EFBIG.
  const std::string command = "bash -c \"ulimit -f 2048; trap '' XFSZ; " +
                              std::string(CRADLE_TOOL_PATH) + " estimate --quiet --model " +
                              testing::DataPath("sample.yaml") + " --mode online --log " + log +
                              " --out " + out + " 2> " + dir + "/err.txt\"";
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string message = ReadAll(dir + "/err.txt");
  EXPECT_NE(message.find("cradle: error: " + out + ": write failed: "), std::string::npos)
      << message;
  EXPECT_EQ(message.find("long.csv: "), std::string::npos) << "blames the log: " << message;
  EXPECT_FALSE(testing::FileExists(out));
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name == "long.csv" || name == "err.txt") << name << " left behind";
  }
}

TEST(Streaming, ABadRowMidStreamFailsWithItsLineAndWritesNoFile) {
  const std::string dir = testing::ScratchDir();
  const std::string log = dir + "/bad.csv", out = dir + "/out.csv";
  std::string text = "t,theta1,theta2\n";
  for (int k = 0; k < 30; ++k) {
    text += std::to_string(0.01 * k) + ",2.35,0.78\n";
  }
  text += "0.5,abc,0.78\n";
  testing::WriteText(log, text);
  const std::string command = std::string(CRADLE_TOOL_PATH) + " estimate --model " +
                              testing::DataPath("sample.yaml") + " --log " + log + " --out " +
                              out + " --mode online 2>" + dir + "/err.txt";
  EXPECT_NE(std::system(command.c_str()), 0);
  EXPECT_FALSE(testing::FileExists(out));
  // The rows before the bad one went to a temporary file, removed on failure.
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name == "bad.csv" || name == "err.txt") << name << " left behind";
  }
  EXPECT_NE(ReadAll(dir + "/err.txt").find("bad.csv:32: column 'theta1'"), std::string::npos)
      << ReadAll(dir + "/err.txt");
}

}  // namespace
}  // namespace cradle
