#include "util/output_checks.h"

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>

#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace internal {
namespace {

namespace fs = std::filesystem;

// An output that is an input by path, through "..", a hard link or a
// symbolic link is refused, naming both; another file is not.
TEST(OutputChecks, AnOutputThatIsAnInputIsRefused) {
  const std::string dir = testing::ScratchDir();
  const std::string log = dir + "/log.csv";
  testing::WriteText(log, "t,theta1,theta2\n");
  fs::create_directories(dir + "/sub");
  ASSERT_EQ(::link(log.c_str(), (dir + "/hard.csv").c_str()), 0);
  fs::create_symlink("log.csv", dir + "/soft.csv");
  const std::vector<NamedPath> inputs = {{"--model", dir + "/model.yaml"}, {"--log", log}};
  for (const std::string& out :
       {log, dir + "/sub/../log.csv", dir + "/hard.csv", dir + "/soft.csv"}) {
    std::string error;
    EXPECT_FALSE(CheckOutputsAreNotInputs(inputs, {{"--out", out}}, &error)) << out;
    EXPECT_EQ(error, "--out " + out + " and --log " + log +
                         " are the same file; the run would overwrite its input (nothing was "
                         "written)");
    EXPECT_FALSE(CheckOutputs(inputs, {{"--out", out}}, &error)) << out;
  }
  std::string error;
  EXPECT_TRUE(CheckOutputsAreNotInputs(inputs, {{"--out", dir + "/e.csv"}}, &error)) << error;
  // Standard input (an empty path) is no file an output could be.
  EXPECT_TRUE(CheckOutputsAreNotInputs({{"--log", ""}}, {{"--out", dir + "/e.csv"}}, &error));
}

TEST(OutputChecks, TwoOutputsThatAreOneFileAreRefused) {
  const std::string dir = testing::ScratchDir();
  std::string error;
  EXPECT_FALSE(CheckOutputsAreDistinct({{"--truth", dir + "/a.csv"}, {"--log", dir + "/./a.csv"}},
                                       &error));
  EXPECT_EQ(error, "--truth " + dir + "/a.csv and --log " + dir +
                       "/./a.csv are the same file; give each output its own path (nothing was "
                       "written)");
  EXPECT_TRUE(CheckOutputsAreDistinct({{"--truth", dir + "/a.csv"}, {"--log", dir + "/b.csv"}},
                                      &error))
      << error;
}

TEST(OutputChecks, UnwritableOutputsAreRefused) {
  const std::string dir = testing::ScratchDir();
  std::string error;
  EXPECT_FALSE(CheckOutputsAreWritable({{"--out", dir}}, &error));
  EXPECT_EQ(error.rfind("--out: " + dir + " is a directory", 0), 0u) << error;
  EXPECT_FALSE(CheckOutputsAreWritable({{"--out", dir + "/nowhere/e.csv"}}, &error));
  EXPECT_EQ(error, "--out: " + dir + "/nowhere/e.csv: the directory " + dir +
                       "/nowhere does not exist");
  EXPECT_TRUE(CheckOutputsAreWritable({{"--out", dir + "/e.csv"}, {"--out", "-"}}, &error))
      << error;
}

// Without a console only files are written: a FIFO and "-" are refused,
// a regular file, a new one and /dev/null are not.
TEST(OutputChecks, FilesOnlyRefusesStreams) {
  const std::string dir = testing::ScratchDir();
  const std::string fifo = dir + "/e.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  fs::create_symlink("e.fifo", dir + "/to_fifo");
  std::string error;
  for (const std::string& out : {fifo, dir + "/to_fifo"}) {
    EXPECT_FALSE(CheckOutputsAreFiles({{"out", out}}, &error)) << out;
    EXPECT_EQ(error, "out: " + out + " is a FIFO; give a regular file's path (nothing was written)");
  }
  EXPECT_FALSE(CheckOutputsAreFiles({{"out", "-"}}, &error));
  EXPECT_NE(error.find("a standard stream"), std::string::npos) << error;
  EXPECT_FALSE(CheckOutputsAreFiles({{"out", dir}}, &error));
  testing::WriteText(dir + "/old.csv", "old\n");
  EXPECT_TRUE(CheckOutputsAreFiles(
      {{"out", dir + "/old.csv"}, {"out", dir + "/new.csv"}, {"out", "/dev/null"}}, &error))
      << error;
  EXPECT_EQ(testing::ReadText(dir + "/old.csv"), "old\n");
}

}  // namespace
}  // namespace internal
}  // namespace cradle
